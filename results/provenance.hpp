#pragma once
// What built this binary and where it runs: recorded with every study, run and fit so a result
// can be traced to the code that produced it.
#include <string>

namespace vdvp::results {

struct Provenance {
  std::string vdvp_version;  // project version from CMake
  std::string git_sha;       // HEAD at configure time, "unknown" outside a checkout
  bool git_dirty = false;    // tracked files modified at configure time
  std::string build_type;    // Release, Debug, ...
  std::string host;          // gethostname()
};

const Provenance& provenance();

}  // namespace vdvp::results
