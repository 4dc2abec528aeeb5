#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <stdexcept>

#include "common/error.hpp"
#include "fits/output_file.hpp"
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

}  // namespace
}  // namespace vdvp::fits
