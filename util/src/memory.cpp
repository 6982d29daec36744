#include "util/memory.hpp"

#include <sys/resource.h>

namespace quadrics::util {

std::size_t peak_memory_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return std::size_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

}  // namespace quadrics::util
