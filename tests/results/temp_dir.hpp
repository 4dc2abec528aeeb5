#pragma once
// Test helpers for the results store: a temporary directory removed at scope exit, file
// snapshots to prove "untouched", and a small synthetic study.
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

namespace vdvp::results::testing {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "vdvp-test-XXXXXX").string();
    char* p = mkdtemp(tmpl.data());
    if (!p) std::abort();
    path_ = p;
  }
  ~TempDir() {
    std::error_code ec;
    // Restore write permission in case a test made things read-only.
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all, ec);
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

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
