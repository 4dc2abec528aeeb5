#include "fits/output_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "common/error.hpp"

namespace vdvp::fits {

namespace {

std::string reason(const std::string& what) { return what + ": " + std::strerror(errno); }

// The temporaries `<name>.tmp.<pid>` beside `path` left by writes whose process is gone (killed
// between its fsync and its rename): named by this function, and no live process will rename
// them. A pid that is alive, or not ours to signal (EPERM), is left alone, so two writers of the
// same file never remove each other's temporary. Best effort: a write does not fail for them.
void remove_stale_temporaries(const std::string& path) {
  const std::filesystem::path p(path);
  const std::filesystem::path dir = p.parent_path().empty() ? "." : p.parent_path();
  const std::string prefix = p.filename().string() + ".tmp.";
  std::vector<std::filesystem::path> stale;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    std::error_code type_ec;
    if (it->is_regular_file(type_ec)) stale.push_back(it->path());
  }
  for (const auto& f : stale) std::filesystem::remove(f, ec);
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& text,
                       const std::function<void()>& before_rename) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path, reason("cannot write file (" + tmp + ")"));
  auto fail = [&](const std::string& what) {
    const std::string msg = reason(what);
    ::close(fd);
    ::unlink(tmp.c_str());
    throw InputError(path, msg);
  };
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write failed");
    done += static_cast<size_t>(n);
  }
  // Data on disk before the name points at it: a crash after the rename must not leave an
  // empty or truncated file under the final name.
  if (::fsync(fd) != 0) fail("fsync failed");
  if (::close(fd) != 0) {
    const std::string msg = reason("close failed");
    ::unlink(tmp.c_str());
    throw InputError(path, msg);
  }
  if (before_rename) {
    try {
      before_rename();
    } catch (...) {
      ::unlink(tmp.c_str());
      throw;
    }
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string msg = reason("rename from " + tmp + " failed");
    ::unlink(tmp.c_str());
    throw InputError(path, msg);
  }
  // The rename itself is durable once the directory is synced.
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  // Only now, with the new file in place: an earlier write killed before its rename left its
  // complete temporary as the one copy of that file beside its committed fits row.
  remove_stale_temporaries(path);
}

}  // namespace vdvp::fits
