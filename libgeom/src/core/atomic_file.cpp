#include "core/atomic_file_impl.hpp"
#include "core/output_target_impl.hpp"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include <fcntl.h>
#include <unistd.h>

#include <geom/core/error.hpp>

namespace geom::detail {

namespace {

[[noreturn]] void fail(const char* who, const std::string& path, const std::string& what,
                       int err) {
  throw Error(ErrorCode::Io, std::string(who) + ": cannot write '" + path + "' (" + what +
                                 ": " + std::strerror(err) + ")");
}

// Writes all of `bytes` to fd; 0, or the errno of the failed write.
int write_all(int fd, std::span<const std::uint8_t> bytes) {
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace

void write_file_atomic(const std::string& given, std::span<const std::uint8_t> bytes,
                       const char* who) {
  if (given.empty())
    throw Error(ErrorCode::Io, std::string(who) + ": cannot write '' (empty path)");
  namespace fs = std::filesystem;
  const std::string path = output_target(given);  // (a link: the file it names)
  const fs::path target(path);
  std::error_code ec;
  if (fs::is_directory(target, ec)) fail(who, path, "target is a directory", EISDIR);
  if (is_special_file(path)) {
    // A device or a FIFO (/dev/null): written into, never replaced.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) fail(who, path, "cannot open", errno);
    if (const int err = write_all(fd, bytes); err != 0) {
      ::close(fd);
      fail(who, path, "write failed", err);
    }
    if (::close(fd) != 0) fail(who, path, "close failed", errno);
    return;
  }
  // The temporary file lives in the target folder so that rename() stays on
  // one file system and is atomic.
  static std::atomic<unsigned> counter{0};
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + "-" +
                          std::to_string(counter.fetch_add(1));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) fail(who, path, "cannot create temporary file", errno);
  if (const int err = write_all(fd, bytes); err != 0) {
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(who, path, "write failed", err);
  }
  if (!keep_mode(fd, path)) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(who, path, "cannot keep the replaced file's permissions", err);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(who, path, "close failed", err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(who, path, "rename failed", err);
  }
}

}  // namespace geom::detail
