#pragma once
// Filler cells: what the blend knows where the cloud has no points.
//
// A cut of the tree tiles the root box with fitted cells and empty leaves (no points, no fit).
// Without a function in the empty leaves, the blended f is undefined there, and a sheet that
// runs into one (or a fitted cell whose quadric has the wrong sign toward the model's empty
// inside) leaves a hole that rays leak through and meshes show as boundary edges. Each empty
// leaf therefore becomes a filler cell: a constant function, tiny (kFillerFraction of its
// smallest extent, in normalized units) so that it changes nothing where a fitted cell weighs,
// with the sign of the region it lies in. Where the fitted cells' weights fade out inside it,
// the filler decides the sign and the blended surface closes there.
//
// The sign: empty leaves are grouped into regions (connected through shared faces). A region
// touching the root box's boundary is outside (+); an enclosed region takes the sign of its
// fitted neighbours' functions at the centres of the faces it shares with them, weighted by
// the faces' areas (a tie is outside). For a closed scan the inside region is enclosed by the
// fitted cells; an open scan has one region, outside, and its sheets close on their back side
// at the edge of the fitted cells' margins.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"

namespace quadrics::core {

inline constexpr double kFillerFraction = 1e-3;

// One filler cell per empty leaf (node index, box), in the given order: kind Filler, `node`
// the empty leaf's node. `fitted` and `empty` together tile `root`.
std::vector<LeafCell> filler_cells(std::span<const LeafCell> fitted,
                                   std::span<const std::pair<std::uint32_t, Box3>> empty,
                                   const Box3& root);

}  // namespace quadrics::core
