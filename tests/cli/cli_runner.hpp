#pragma once
// Test helpers for the vdvp command: run the built binary as a child process with stdout and
// stderr captured to files, a wall-clock limit (a hang is a failure, not a stuck test), and a
// temporary directory for fixtures built from the shipped inputs.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support.hpp"

namespace vdvp::cli::testing {

inline std::string source_path(const std::string& rel) {
  return (std::filesystem::path(VDVP_SOURCE_DIR) / rel).string();
}
inline std::string vdvp_binary() {
  return (std::filesystem::path(VDVP_BINARY_DIR) / "cli" / "vdvp").string();
}

using test_support::read_text;
using test_support::TempDir;
using test_support::write_text;

inline nlohmann::json read_json(const std::string& path) {
  return nlohmann::json::parse(read_text(path));
}

inline void write_json(const std::string& path, const nlohmann::json& j) {
  write_text(path, j.dump(2));
}

struct RunResult {
  int exit_code = -1;  // 128 + signal when the child was killed
  bool timed_out = false;
  double seconds = 0;
  std::string out, err;
};

// Runs `vdvp args...`; the child is killed after timeout_s. Output goes to files rather than
// pipes so a chatty child can never block on a full pipe. A non-empty `cwd` is the child's
// working directory.
inline RunResult run_vdvp(const std::vector<std::string>& args, double timeout_s = 60,
                          const std::string& cwd = "") {
  const TempDir io;
  const std::string out_file = io.file("stdout"), err_file = io.file("stderr");
  std::vector<std::string> argv_s = {vdvp_binary()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  RunResult r;
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) std::abort();
  if (pid == 0) {
    const int fo = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int fe = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fo < 0 || fe < 0) _exit(126);
    dup2(fo, STDOUT_FILENO);
    dup2(fe, STDERR_FILENO);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(125);
    execv(argv[0], argv.data());
    _exit(127);  // binary missing: build the vdvp target first
  }
  int status = 0;
  while (true) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (el > timeout_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (WIFEXITED(status))
    r.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status))
    r.exit_code = 128 + WTERMSIG(status);
  r.out = read_text(out_file);
  r.err = read_text(err_file);
  return r;
}

// A test suite whose tests share one vdvp run (a run costs up to seconds): before the first
// test, Derived::run(dir) writes its inputs into the suite's temporary directory and runs vdvp;
// the tests read dir_ and run_; the directory is removed after the last test.
template <class Derived>
class SharedRunSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    run_ = new RunResult(Derived::run(*dir_));
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
    delete dir_;
    dir_ = nullptr;
  }
  static inline TempDir* dir_ = nullptr;
  static inline RunResult* run_ = nullptr;
};

// For assertion messages: everything a failing check needs to be understood.
inline std::string describe(const RunResult& r) {
  std::ostringstream s;
  s << "exit " << r.exit_code << (r.timed_out ? " (timed out)" : "") << " after " << r.seconds
    << " s\n--- stdout ---\n"
    << r.out.substr(0, 4000) << "\n--- stderr ---\n"
    << r.err.substr(0, 4000);
  return s.str();
}

// CSV as header cells + rows of cells (no quoting: vdvp writes plain numeric CSV).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

inline Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) c.header = split_csv_line(line);
  while (std::getline(in, line))
    if (!line.empty()) c.rows.push_back(split_csv_line(line));
  return c;
}

inline int column(const Csv& c, const std::string& name) {
  for (size_t i = 0; i < c.header.size(); ++i)
    if (c.header[i] == name) return static_cast<int>(i);
  return -1;
}

}  // namespace vdvp::cli::testing
