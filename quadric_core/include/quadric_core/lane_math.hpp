#pragma once
// Lane-generic arithmetic, so the intersection kernel is written once and runs either on one
// double (one ray: the reference tracer, single-ray callbacks) or on a vector of doubles (the
// lanes of a packet). Every operation is the same IEEE operation per lane in both forms, with
// the same NaN and signed-zero behaviour (min/max are std::min/std::max's `b < a ? b : a`), so
// a lane of a vector computes bit for bit what the scalar form computes, provided the compiler
// does not contract a * b + c into an FMA: the project builds with -ffp-contract=off.
//
// Vectors are GCC/Clang vector extensions: the compiler lowers them to SSE2, AVX2 or AVX-512
// according to the -m flags of the file including this (quadric_core/src/
// intersect_packet_<isa>.cpp), with no intrinsics here. Each file uses the vector that fills one
// of its registers: GCC 12 turns comparisons on wider vectors into one scalar compare per lane,
// and does the same inside functions with a target attribute or target_clones, which is why
// there is one file per ISA rather than one multi-versioned function.
#include <cmath>
#include <type_traits>

namespace quadrics::core::lanes {

// One register of doubles: SSE2, AVX2, AVX-512.
using Double2 = double __attribute__((vector_size(16)));
using Double4 = double __attribute__((vector_size(32)));
using Double8 = double __attribute__((vector_size(64)));

template <class V>
inline constexpr int width = int(sizeof(V) / sizeof(double));

template <class V>
inline constexpr bool is_vector = !std::is_same_v<V, double>;

// The comparison result: bool for double, a vector of 0 / -1 integers for vectors.
template <class V>
using Mask = decltype(V{} < V{});

template <class V>
[[gnu::always_inline]] inline V broadcast(double x) {
  if constexpr (is_vector<V>) {
    V v;
    for (int i = 0; i < width<V>; ++i) v[i] = x;
    return v;
  } else {
    return x;
  }
}

template <class M, class V>
[[gnu::always_inline]] inline V select(M m, V a, V b) {
  return m ? a : b;
}

template <class V>
[[gnu::always_inline]] inline V min(V a, V b) {
  return b < a ? b : a;  // std::min
}

template <class V>
[[gnu::always_inline]] inline V max(V a, V b) {
  return a < b ? b : a;  // std::max
}

// f applied to each lane (to x itself for a double). Written per lane: the compiler emits one
// vector instruction where there is one (sqrtpd with -fno-math-errno, a sign mask for abs).
template <class V, class F>
[[gnu::always_inline]] inline V per_lane(V x, F f) {
  if constexpr (is_vector<V>) {
    V r;
    for (int i = 0; i < width<V>; ++i) r[i] = f(x[i]);
    return r;
  } else {
    return f(x);
  }
}

template <class V>
[[gnu::always_inline]] inline V sqrt(V x) {
  return per_lane(x, [](double a) { return std::sqrt(a); });
}

template <class V>
[[gnu::always_inline]] inline V abs(V x) {
  return per_lane(x, [](double a) { return std::abs(a); });
}

namespace detail {
// OR of all lanes in every lane, by butterfly shuffles: a handful of vector instructions where
// a loop over the lanes would move each one to a general register.
template <class M>
[[gnu::always_inline]] inline M or_across(M m) {
  constexpr int w = int(sizeof(M) / sizeof(m[0]));
  static_assert(w == 2 || w == 4 || w == 8);
  if constexpr (w == 8) m |= __builtin_shufflevector(m, m, 4, 5, 6, 7, 0, 1, 2, 3);
  if constexpr (w >= 4) {
    if constexpr (w == 8)
      m |= __builtin_shufflevector(m, m, 2, 3, 0, 1, 6, 7, 4, 5);
    else
      m |= __builtin_shufflevector(m, m, 2, 3, 0, 1);
  }
  if constexpr (w == 8)
    m |= __builtin_shufflevector(m, m, 1, 0, 3, 2, 5, 4, 7, 6);
  else if constexpr (w == 4)
    m |= __builtin_shufflevector(m, m, 1, 0, 3, 2);
  else
    m |= __builtin_shufflevector(m, m, 1, 0);
  return m;
}

template <class M>
[[gnu::always_inline]] inline M lane_bits() {
  M b;
  for (int i = 0; i < int(sizeof(M) / sizeof(b[0])); ++i) b[i] = 1 << i;
  return b;
}
}  // namespace detail

// The complement of a mask (lane by lane).
template <class M>
[[gnu::always_inline]] inline M negate(M m) {
  if constexpr (std::is_integral_v<M>) {
    return !m;
  } else {
    return ~m;
  }
}

// Whether any lane of the mask is set.
template <class M>
[[gnu::always_inline]] inline bool any(M m) {
  if constexpr (std::is_integral_v<M>) {
    return m;
  } else {
    return detail::or_across(m)[0] != 0;
  }
}

// Bit i set when lane i of the vector mask is.
template <class M>
[[gnu::always_inline]] inline unsigned bits(M m) {
  return unsigned(detail::or_across(m & detail::lane_bits<M>())[0]);
}

// The vector mask whose lane i is set when bit i of `b` is.
template <class V>
[[gnu::always_inline]] inline Mask<V> from_bits(unsigned b) {
  using M = Mask<V>;
  return ((M{} + b) & detail::lane_bits<M>()) != 0;
}

}  // namespace quadrics::core::lanes
