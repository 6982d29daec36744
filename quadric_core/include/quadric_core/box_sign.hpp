#pragma once
// Conservative signs of the surface's functions over boxes: where no surface can be. The Embree
// plugin's surface boxes (the BVH bounds of a cell's surface) and the polygonizer's skipped
// blocks use them.
#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "quadric_core/blend.hpp"
#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::core {

// +1 or -1 when the cell's F keeps that strict sign on the box [lo, hi] (normalized
// coordinates), 0 when it may vanish there: on a box with center x and half-extents h (local
// coordinates), F(x + e) = F(x) + grad F(x).e + e^T M e exactly, so |F(x + e) - F(x)| <=
// sum |g_a| h_a + sum |M_ab| h_a h_b, widened for rounding (in the box's size and in F's
// terms). A feature cell's sheets' signs are combined as its F combines them.
int strict_sign_on_box(const ClippedQuadric& cell, const Vec3& lo, const Vec3& hi);

// Bounds of the cell's G = F / inv_scale (normalized length units) over the box, as
// strict_sign_on_box bounds F: {lowest, highest}.
std::array<double, 2> value_range_on_box(const ClippedQuadric& cell, const Vec3& lo,
                                         const Vec3& hi);

// +1 or -1 when f keeps that strict sign on the box [lo, hi] inside the region (closed): the
// sum over its weighers (the fitted ones, if any) of each one's weight range (its axis ramps are
// monotone there) times its value range; 0 when f may vanish there. Caps are the caller's.
int region_sign_on_box(const Blend& blend, std::span<const LeafCell> cells,
                       const Blend::Region& region, const Vec3& lo, const Vec3& hi);
// The same for the cells `weighers` (ascending, at most 64; bit i of `fillers`: weighers[i] is
// a filler) of a box being made a region.
int region_sign_on_box(const Blend& blend, std::span<const LeafCell> cells,
                       std::span<const std::uint32_t> weighers, std::uint64_t fillers,
                       const Vec3& lo, const Vec3& hi);
// The same from the weighers' value ranges on the box (value_range_on_box; value_ranges[i] is
// weighers[i]'s, read only for the cells that count: the fitted ones, or the fillers if none is).
int region_sign_on_box(const Blend& blend, std::span<const std::uint32_t> weighers,
                       std::uint64_t fillers, std::span<const std::array<double, 2>> value_ranges,
                       const Vec3& lo, const Vec3& hi);

// Whether cell j's weight reaches into the box [lo, hi] (its grown box meets the box's inside).
bool weighs_on_box(const Blend& blend, std::uint32_t j, const Vec3& lo, const Vec3& hi);

// Cell j's part of the blend on the box [lo, hi]: nothing when its weight does not reach the
// box, else strict_sign_on_box on the box cut to j's grown box (where its weight lives).
std::optional<int> weighted_sign_on_box(const Blend& blend, std::span<const LeafCell> cells,
                                        std::uint32_t j, const Vec3& lo, const Vec3& hi);

enum class BlendSign { MayVanish, Positive, Negative, Unweighted };

// The blend f = sum w_j G_j / sum w_j (weights >= 0) on the box [lo, hi], from the cells among
// k and its neighbours whose weight reaches the box: Positive or Negative when each of them
// keeps that one strict sign on the box (weighted_sign_on_box), MayVanish otherwise, Unweighted
// when none reaches it. Every cell weighing on a box inside k's box is among k and its neighbours.
// The root box's caps (f < 0 on a face of the root, Blend::root_faces) are the caller's to add.
BlendSign blend_sign_on_box(const Blend& blend, std::span<const LeafCell> cells, std::uint32_t k,
                            const Vec3& lo, const Vec3& hi);

}  // namespace quadrics::core
