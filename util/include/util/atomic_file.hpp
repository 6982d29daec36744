#pragma once
// Every output file of the tool is written through AtomicFile: the bytes go to a temporary
// beside the target (same directory, hence same filesystem, so the rename is atomic), which is
// flushed, synced and checked, then renamed over the target. A failed or interrupted write
// (disk full, file size limit, crash) thus never leaves a truncated target: the old file keeps
// its bytes, the temporary is removed, and the error names the target.
#include <cstdio>
#include <filesystem>
#include <string_view>

namespace quadrics::util {

class AtomicFile {
 public:
  // Creates the temporary. Throws quadrics::Error(target, ...) when the target is a directory
  // or its directory is not writable.
  explicit AtomicFile(std::filesystem::path target);
  // Removes the temporary unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // For writers that print (fprintf): their errors are caught by commit(), which checks the
  // stream's error flag.
  std::FILE* stream() const { return file_; }
  // Throws quadrics::Error(target, "write failed: ...") on a short write.
  void write(const void* data, std::size_t size);
  void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }
  // Flushes, syncs and closes the temporary, checking each step, then renames it over the
  // target. Throws quadrics::Error(target, ...) on any failure, the target untouched.
  void commit();

  const std::filesystem::path& target() const { return target_; }

 private:
  [[noreturn]] void fail_with_errno(const char* what, int error);

  std::filesystem::path target_, temporary_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// The whole file at once through an AtomicFile.
void write_file_atomically(const std::filesystem::path& target, std::string_view bytes);

}  // namespace quadrics::util
