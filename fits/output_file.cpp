#include "fits/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "common/error.hpp"

namespace vdvp::fits {

namespace {

std::string reason(const std::string& what) { return what + ": " + std::strerror(errno); }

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
}

}  // namespace vdvp::fits
