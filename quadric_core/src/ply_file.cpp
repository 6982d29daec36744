#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "quadric_core/ply.hpp"

namespace quadrics {

// POSIX read() into an uninitialized buffer: one pass over the data, no stream overhead.
FileBytes read_file_bytes(const std::filesystem::path& path) {
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error(path.string() + ": cannot open: " + what);
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat info {};
  if (::fstat(fd, &info) != 0) fail(std::strerror(errno));
  if (S_ISDIR(info.st_mode)) fail("is a directory");
  if (!S_ISREG(info.st_mode)) fail("not a regular file");
  FileBytes bytes;
  bytes.size = static_cast<std::size_t>(info.st_size);
  bytes.data = std::make_unique_for_overwrite<char[]>(bytes.size + 1);
  std::size_t done = 0;
  while (done < bytes.size) {
    const ssize_t n = ::read(fd, bytes.data.get() + done, bytes.size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error(path.string() + ": read failed: " + std::strerror(errno));
    if (n == 0) break;  // the file shrank while reading
    done += static_cast<std::size_t>(n);
  }
  bytes.size = done;
  bytes.data[done] = '\0';
  return bytes;
}

}  // namespace quadrics
