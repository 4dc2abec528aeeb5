#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/error.hpp"
#include "fits/output_file.hpp"
#include "results/store.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

using test_support::read_text;
using test_support::TempDir;

int files_in(const std::filesystem::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(OutputFile, WritesAndReplaces) {
  TempDir t;
  const auto path = t.file("coeffs.json");
  write_file_atomic(path, "{\"a\": 1}\n");
  EXPECT_EQ(read_text(path), "{\"a\": 1}\n");
  bool called = false;
  write_file_atomic(path, "{\"a\": 2}\n", [&] {
    called = true;
    EXPECT_EQ(read_text(path), "{\"a\": 1}\n");  // the old file until the rename
  });
  EXPECT_TRUE(called);
  EXPECT_EQ(read_text(path), "{\"a\": 2}\n");
  EXPECT_EQ(files_in(t.path()), 1);  // no temporary left behind
}

TEST(OutputFile, MissingDirectoryIsInputErrorAndNoFile) {
  TempDir t;
  const auto path = (t.path() / "no-such-dir" / "coeffs.json").string();
  EXPECT_THROW(write_file_atomic(path, "{}"), InputError);
  EXPECT_EQ(files_in(t.path()), 0);
}

TEST(OutputFile, FailedWriteLeavesTheOldFileAndNoPartialOne) {
  // A write that fails half-way (file size limit: EFBIG, like a full disk) must leave neither
  // a truncated coefficient file nor the temporary behind. Root ignores directory permissions,
  // so the limit is the portable way to make the write itself fail.
  TempDir t;
  const auto path = t.file("coeffs.json");
  write_file_atomic(path, "old\n");
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string msg;
  try {
    write_file_atomic(path, std::string(1 << 20, 'x'));
  } catch (const InputError& e) {
    msg = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_NE(msg.find("write failed"), std::string::npos) << msg;
  EXPECT_EQ(read_text(path), "old\n");
  EXPECT_EQ(files_in(t.path()), 1);
}

TEST(OutputFile, FailureBeforeRenameKeepsTheOldFile) {
  TempDir t;
  const auto path = t.file("coeffs.json");
  write_file_atomic(path, "old\n");
  EXPECT_THROW(write_file_atomic(path, "new\n", [] { throw std::runtime_error("db commit"); }),
               std::runtime_error);
  EXPECT_EQ(read_text(path), "old\n");
  EXPECT_EQ(files_in(t.path()), 1);
}

// A pid no process has: a child that exited and was reaped (until the kernel reuses it, which
// takes the whole pid space to wrap).
pid_t dead_pid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

TEST(OutputFile, RemovesOnlyStaleTemporariesOfItsOwnFile) {
  TempDir t;
  const auto path = t.file("coeffs.json");
  const std::string dead = std::to_string(dead_pid());
  const std::string stale = path + ".tmp." + dead;
  const std::string live = path + ".tmp." + std::to_string(getppid());  // another writer's
  const std::string other_file = t.file("other.json.tmp." + dead);
  const std::string not_a_pid = path + ".tmp.notes";
  for (const auto& f : {stale, live, other_file, not_a_pid})
    test_support::write_text(f, "{\"partial\": true}\n");
  // A failed write keeps them (nothing new is in place yet).
  EXPECT_THROW(write_file_atomic(path, "new\n", [] { throw std::runtime_error("db commit"); }),
               std::runtime_error);
  EXPECT_TRUE(std::filesystem::exists(stale));
  write_file_atomic(path, "new\n");
  EXPECT_EQ(read_text(path), "new\n");
  EXPECT_FALSE(std::filesystem::exists(stale)) << stale;
  EXPECT_TRUE(std::filesystem::exists(live)) << "a live process's temporary was removed";
  EXPECT_TRUE(std::filesystem::exists(other_file)) << "another file's temporary was removed";
  EXPECT_TRUE(std::filesystem::exists(not_a_pid));
  EXPECT_EQ(files_in(t.path()), 4);
}

// vdvp fit's order (cli/cmd_fit.cpp): temporary file written and fsynced, then the fits row
// committed, then the rename. SIGKILL at each point between them: the file under the final
// name always has a committed fits row of the same content (never a file without its row), and
// the one state where a new row has no file in place keeps the complete file beside it.
TEST(OutputFile, FileAndFitsRowAgreeAfterAKillAtAnyPoint) {
  const nlohmann::json old_fit = {{"models", {{"m", 1}}}}, new_fit = {{"models", {{"m", 2}}}};
  for (int kill_at = 0; kill_at < 3; ++kill_at) {
    SCOPED_TRACE("kill point " + std::to_string(kill_at));
    TempDir t;
    const std::string db = t.file("r.db"), path = t.file("coeffs.json");
    {
      results::Store s(db);
      s.insert_fit("surrogate", "", "", old_fit.dump(), {});
    }
    write_file_atomic(path, old_fit.dump(2) + "\n");
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      results::Store s(db);
      write_file_atomic(path, new_fit.dump(2) + "\n", [&] {
        if (kill_at == 0) raise(SIGKILL);  // before the row's COMMIT
        s.insert_fit("surrogate", "", "", new_fit.dump(), {});
        if (kill_at == 1) raise(SIGKILL);  // row committed, file not renamed
      });
      raise(SIGKILL);  // after the rename
      _exit(0);
    }
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status));
    std::vector<nlohmann::json> rows;
    {
      results::StoreOptions ro;
      ro.read_only = true;
      results::Store s(db, ro);
      auto q = s.db().prepare("SELECT result FROM fits ORDER BY fit_id");
      while (q.step()) rows.push_back(nlohmann::json::parse(q.col_text(0)));
    }
    const auto file = nlohmann::json::parse(read_text(path));
    EXPECT_NE(std::find(rows.begin(), rows.end(), file), rows.end()) << "a file without its row";
    std::vector<std::string> tmps;
    for (const auto& e : std::filesystem::directory_iterator(t.path()))
      if (e.path().filename().string().rfind("coeffs.json.tmp.", 0) == 0)
        tmps.push_back(e.path().string());
    if (kill_at == 0) {
      EXPECT_EQ(rows, std::vector<nlohmann::json>{old_fit});
      EXPECT_EQ(file, old_fit);
    } else if (kill_at == 1) {
      EXPECT_EQ(rows, (std::vector<nlohmann::json>{old_fit, new_fit}));
      EXPECT_EQ(file, old_fit);
      ASSERT_EQ(tmps.size(), 1u);  // nothing lost: the new file complete, beside the old one
      EXPECT_EQ(nlohmann::json::parse(read_text(tmps[0])), new_fit);
      // The next run's write puts its file in place and removes the killed run's temporary.
      write_file_atomic(path, new_fit.dump(2) + "\n");
      EXPECT_EQ(nlohmann::json::parse(read_text(path)), new_fit);
      EXPECT_FALSE(std::filesystem::exists(tmps[0])) << tmps[0];
    } else {
      EXPECT_EQ(rows, (std::vector<nlohmann::json>{old_fit, new_fit}));
      EXPECT_EQ(file, new_fit);
      EXPECT_TRUE(tmps.empty());
    }
  }
}

}  // namespace
}  // namespace vdvp::fits
