#pragma once
#include <cstdint>

namespace quadrics::reconstruction {

// Spreads the low 21 bits of v so that two zero bits separate each: OR-ing three spread
// coordinates, shifted by 0, 1 and 2, gives their 63-bit Morton code.
inline std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace quadrics::reconstruction
