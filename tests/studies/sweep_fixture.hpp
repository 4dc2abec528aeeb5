#pragma once
// Helpers for the runner tests: a synthetic study built in code (no files, no engine) and
// re-executing this test binary as a child process (kill/resume, MPI).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <string>
#include <vector>

#include "results/export.hpp"
#include "studies/study.hpp"
#include "studies/synthetic.hpp"
#include "tests/results/temp_dir.hpp"

extern char** environ;

namespace vdvp::studies::testing {

using results::testing::TempDir;

// n points over two factors; the resolved case differs per point so every key is distinct.
inline Study synthetic_study(int64_t n, const std::string& name = "synthetic") {
  Study s;
  s.name = name;
  s.source_path = "<test>";
  s.definition = {{"name", name}, {"n", n}};
  s.factor_columns = {"speed_rpm", "p_out_bar"};
  for (int64_t i = 0; i < n; ++i) {
    DesignPoint p;
    p.index = i;
    const double speed = 600.0 + 10.0 * static_cast<double>(i);
    const double p_out = 5.0 + 0.125 * static_cast<double>(i % 17);
    p.resolved_case = {{"pump", {{"name", "test"}}},
                       {"operating_point", {{"speed_rpm", speed}, {"p_out_bar", p_out}}}};
    p.factors = {{"speed_rpm", speed}, {"p_out_bar", p_out}};
    s.points.push_back(std::move(p));
  }
  return s;
}

// What synthetic_evaluator computes for point i of synthetic_study.
inline double expected_syn_sum(const Study& s, int64_t i) {
  const auto& f = s.points[static_cast<size_t>(i)].factors;
  return f[0].second + 2 * f[1].second;
}

inline std::string export_without_timing(const std::string& db, const std::string& study) {
  results::StoreOptions so;
  so.read_only = true;
  results::Store store(db, so);
  std::ostringstream out;
  results::ExportOptions eo;
  eo.timing = false;
  results::export_csv(store, study, out, eo);
  return out.str();
}

// Starts `argv` with `extra_env` added to this process's environment; returns the pid.
inline pid_t spawn(const std::vector<std::string>& argv,
                   const std::vector<std::string>& extra_env) {
  std::vector<std::string> env_store(extra_env);
  for (char** e = environ; *e; ++e) env_store.emplace_back(*e);
  std::vector<char*> envp, args;
  for (auto& e : env_store) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::vector<std::string> argv_store(argv);
  for (auto& a : argv_store) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, args[0], nullptr, nullptr, args.data(), envp.data()) != 0) return -1;
  return pid;
}

// Exit code of a child, 128 + signal if it was killed, -1 on error.
inline int wait_exit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

inline std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  return n > 0 ? std::string(buf, static_cast<size_t>(n)) : "";
}

}  // namespace vdvp::studies::testing
