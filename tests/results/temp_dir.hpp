#pragma once
// Test helpers for the results store: the shared temporary directory and file I/O, directory
// listings to prove "untouched", and a small synthetic study.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "results/store.hpp"
#include "tests/support.hpp"

namespace vdvp::results::testing {

using test_support::read_text;
using test_support::TempDir;
using test_support::write_text;

// Names of the files in a directory, sorted: shows that no -wal/-shm/-journal appeared.
inline std::vector<std::string> dir_listing(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().filename());
  std::sort(out.begin(), out.end());
  return out;
}

inline std::string fake_key(int64_t i) {
  std::string k = std::to_string(i);
  return std::string(64 - k.size(), 'a') + k;
}

// n cases with one factor x = index and key fake_key(index + key_offset).
inline std::vector<CaseSpec> make_cases(int64_t n, int64_t key_offset = 0) {
  std::vector<CaseSpec> cases;
  for (int64_t i = 0; i < n; ++i) {
    CaseSpec c;
    c.index = i;
    c.key = fake_key(i + key_offset);
    c.params = "{\"x\":" + std::to_string(i) + "}";
    c.factors = {{"x", static_cast<double>(i)}};
    cases.push_back(std::move(c));
  }
  return cases;
}

inline StudySpec make_spec(const std::string& name = "demo") {
  StudySpec s;
  s.name = name;
  s.definition = "{\"name\":\"" + name + "\"}";
  s.factor_columns = {"x"};
  s.model_version = "test-model-1";
  return s;
}

inline CaseResult done_result(int64_t case_id, double x) {
  CaseResult r;
  r.case_id = case_id;
  r.wall_time_s = 0.001;
  r.solver = {{"steps", 10}, {"rhs_evals", 20}, {"jac_evals", 2}, {"failures", 0}};
  r.scalars = {{"y", 2 * x}, {"z", x * x}};
  return r;
}

}  // namespace vdvp::results::testing
