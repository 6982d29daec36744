#include "util/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <random>
#include <string>

#include "util/error.hpp"

namespace quadrics::util {
namespace {

// ".NAME.tmp-XXXXXXXX" beside the target: hidden, and telling whose it is if a crash leaves it.
std::filesystem::path temporary_beside(const std::filesystem::path& target, std::uint32_t tag) {
  char suffix[24];
  std::snprintf(suffix, sizeof suffix, ".tmp-%08x", tag);
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on `"." + std::string`.
  std::string name(1, '.');
  name.append(target.filename().string()).append(suffix);
  return target.parent_path() / name;
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  std::error_code ec;
  if (std::filesystem::is_directory(target_, ec)) fail(target_.string(), "is a directory");
  if (target_.filename().empty()) fail(target_.string(), "names no file");
  // A fresh file gets 0666 less the umask, as fopen would give; a replaced one keeps its mode.
  struct stat old {};
  const bool replacing = ::stat(target_.c_str(), &old) == 0 && S_ISREG(old.st_mode);
  std::random_device random;
  int fd = -1;
  for (int attempt = 0; fd < 0 && attempt < 16; ++attempt) {
    temporary_ = temporary_beside(target_, random());
    fd = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) fail(target_.string(), std::string("cannot write: ") + std::strerror(errno));
  if (replacing) (void)::fchmod(fd, old.st_mode & 07777);
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    const int error = errno;
    ::close(fd);
    fail_with_errno("cannot write", error);
  }
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (file_) std::fclose(file_);
  std::error_code ec;
  std::filesystem::remove(temporary_, ec);
}

void AtomicFile::fail_with_errno(const char* what, int error) {
  if (file_) std::fclose(file_), file_ = nullptr;
  std::error_code ec;
  std::filesystem::remove(temporary_, ec);
  fail(target_.string(), std::string(what) + ": " + std::strerror(error));
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (size > 0 && std::fwrite(data, 1, size, file_) != size) fail_with_errno("write failed", errno);
}

// Each step's errno is taken right after it fails, before anything else can change it. fsync
// also reports a write the kernel could not complete (a full disk under delayed allocation);
// EINVAL only says the file (a pipe, a special file system) cannot be synced.
void AtomicFile::commit() {
  if (std::fflush(file_) != 0) fail_with_errno("write failed", errno);
  if (std::ferror(file_)) fail_with_errno("write failed", errno ? errno : EIO);
  if (::fsync(::fileno(file_)) != 0 && errno != EINVAL) fail_with_errno("write failed", errno);
  const int closed = std::fclose(file_);
  file_ = nullptr;
  if (closed != 0) fail_with_errno("write failed", errno);
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) fail_with_errno("cannot replace", errno);
  committed_ = true;
}

void write_file_atomically(const std::filesystem::path& target, std::string_view bytes) {
  AtomicFile file(target);
  file.write(bytes);
  file.commit();
}

}  // namespace quadrics::util
