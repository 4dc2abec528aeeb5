// Runs the matplotlib side of vdvp report / plot as a child process (see run_python.hpp).
#include "cli/run_python.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>

namespace vdvp::cli {
namespace fs = std::filesystem;

PythonPaths python_paths() {
  PythonPaths p;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  p.vdvp = ec ? "vdvp" : exe.string();
  const fs::path share = ec ? fs::path() : exe.parent_path().parent_path() / "share" / "vdvp";
  if (!ec && fs::exists(share / "python" / "vdvp_report" / "__main__.py")) {
    p.package_dir = (share / "python").string();
    p.data_dir = (share / "studies").string();
  } else {
    p.package_dir = VDVP_PYTHON_SOURCE_DIR;
    p.data_dir = VDVP_STUDIES_SOURCE_DIR;
  }
  const char* env = std::getenv("VDVP_PYTHON");
  if (env && *env)
    p.interpreter = env;
  else if (fs::exists("/usr/bin/python3"))
    p.interpreter = "/usr/bin/python3";
  else
    p.interpreter = "python3";
  return p;
}

int run_vdvp_report(const std::vector<std::string>& args) {
  const PythonPaths p = python_paths();
  std::vector<std::string> argv_s = {p.interpreter, "-m",         "vdvp_report", "--vdvp",
                                     p.vdvp,        "--data-dir", p.data_dir};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::string pythonpath = p.package_dir;
  if (const char* old = std::getenv("PYTHONPATH"); old && *old)
    pythonpath += ":" + std::string(old);

  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start " + p.interpreter + " (fork failed)");
  if (pid == 0) {
    setenv("PYTHONPATH", pythonpath.c_str(), 1);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error("waiting for " + p.interpreter + " failed");
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  const int rc = WEXITSTATUS(status);
  if (rc == 127)
    throw std::runtime_error("cannot run " + p.interpreter +
                             " (install python3-matplotlib python3-numpy: "
                             "bash scripts/install-deps.sh)");
  return rc;
}

}  // namespace vdvp::cli
