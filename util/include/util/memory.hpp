#pragma once
#include <cstddef>

namespace quadrics::util {

// Peak resident set size of this process, in bytes (getrusage).
std::size_t peak_memory_bytes();

}  // namespace quadrics::util
