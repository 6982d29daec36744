#pragma once
// Counter-based random numbers: every sample's numbers are a pure function of (seed, pixel,
// sample, dimension), so images do not depend on the thread count or the tile order.
#include <cmath>
#include <cstdint>
#include <utility>

namespace quadrics::renderer {

// SplitMix64 finalizer: a bijective avalanche mix of 64 bits.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
constexpr std::uint64_t hash64(std::uint64_t a, std::uint64_t b) {
  return mix64(a * 0x9e3779b97f4a7c15ULL + mix64(b + 0x632be59bd9b4e019ULL));
}
// Top 24 bits as a float-exact uniform in [0, 1).
constexpr double uniform01(std::uint64_t h) { return double(h >> 40) * (1.0 / 16777216.0); }

// A stream of uniforms for one (pixel, sample): next() hashes a running counter.
class SampleRng {
 public:
  SampleRng() = default;
  SampleRng(std::uint64_t seed, std::uint64_t pixel, std::uint64_t sample)
      : key_(hash64(hash64(seed, pixel), sample)) {}
  float next() { return float(uniform01(hash64(key_, counter_++))); }

 private:
  std::uint64_t key_ = 0;
  std::uint64_t counter_ = 0;
};

// Strata for n samples: the most square nx * ny = n grid (nx <= ny).
inline std::pair<int, int> strata(int n) {
  int nx = int(std::sqrt(double(n)));
  while (nx > 1 && n % nx != 0) --nx;
  return {nx, n / nx};
}

}  // namespace quadrics::renderer
