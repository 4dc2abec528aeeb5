#pragma once
// `vdvp report` and `vdvp plot` draw with matplotlib: they run `python3 -m vdvp_report` (the
// pure-Python package python/vdvp_report/) with the package on PYTHONPATH and this binary's path,
// so the figures' simulations and analyses run on the same vdvp.
#include <string>
#include <vector>

namespace vdvp::cli {

struct PythonPaths {
  std::string
      interpreter;  // $VDVP_PYTHON, else /usr/bin/python3 (Debian's matplotlib), else python3
  std::string package_dir;  // the directory holding vdvp_report/
  std::string data_dir;     // the shipped studies/ (control systems, cycles, pumps)
  std::string vdvp;         // this binary
};

// The installed layout (<prefix>/share/vdvp/{python,studies} beside <prefix>/bin/vdvp) when it
// exists, else the source tree this binary was built from.
PythonPaths python_paths();

// Runs `python -m vdvp_report --vdvp BIN --data-dir DIR args...` and returns its exit code
// (0 ok, 2 bad input, 3 a vdvp run failed, 1 anything else; 128 + N when killed by signal N).
int run_vdvp_report(const std::vector<std::string>& args);

}  // namespace vdvp::cli
