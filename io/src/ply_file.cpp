#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "io/ply.hpp"
#include "util/error.hpp"

namespace quadrics::io {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;

}  // namespace

void prefer_huge_pages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  if (bytes < kHugePage) return;
  // Only whole huge pages inside the range: madvise wants page-aligned starts.
  const std::uintptr_t begin =
      (reinterpret_cast<std::uintptr_t>(data) + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHugePage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data, (void)bytes;
#endif
}

FileBytes::FileBytes(FileBytes&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      mapped_(std::exchange(other.mapped_, 0)) {}

FileBytes& FileBytes::operator=(FileBytes&& other) noexcept {
  if (this != &other) {
    this->~FileBytes();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    mapped_ = std::exchange(other.mapped_, 0);
  }
  return *this;
}

FileBytes::~FileBytes() {
  if (mapped_ > 0) ::munmap(data_, mapped_);
}

// read() into an anonymous mapping: one copy out of the page cache, no stream overhead, and
// no SIGBUS if the file is truncated meanwhile (as a file mapping would risk).
FileBytes read_file_bytes(const std::filesystem::path& path) {
  const auto fail = [&](const std::string& what) {
    quadrics::fail(path.string(), "cannot open: " + what);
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
  const std::size_t size = static_cast<std::size_t>(info.st_size);
  if (size == 0) return bytes;
  const std::size_t mapped = (size + kHugePage - 1) & ~(kHugePage - 1);
  void* memory =
      ::mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED)
    quadrics::fail(path.string(), "cannot allocate " + std::to_string(size) + " bytes");
  bytes.data_ = static_cast<char*>(memory);
  bytes.mapped_ = mapped;
  prefer_huge_pages(memory, mapped);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::read(fd, bytes.data_ + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) quadrics::fail(path.string(), std::string("read failed: ") + std::strerror(errno));
    if (n == 0) break;  // the file shrank while reading
    done += static_cast<std::size_t>(n);
  }
  bytes.size_ = done;
  return bytes;
}

}  // namespace quadrics::io
