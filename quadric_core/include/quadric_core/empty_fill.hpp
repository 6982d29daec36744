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
// The sign, from local votes: an empty leaf whose fitted neighbours agree (their functions'
// signs at the centres of the faces it shares with them, weighted by the faces' areas, at
// least half of that area one way) takes their sign; one on the root box's boundary without
// such a vote is outside (+); every other empty leaf takes the sign of the nearest of those
// through shared faces (breadth first, in index order); a connected group of empty leaves with
// none of them takes its total vote (a tie is outside). Not one sign per connected region: at
// fine error levels cells come down to the point spacing, some empty leaves lie across the
// surface layer, and a chain of them joins the inside to the outside (bunny 1M at --error
// 1e-4: a second, outer shell, Chamfer 5.9e-3 -> 2.9e-5 with local votes). For a closed scan
// the inside takes the inside's votes; an open scan's sheets close on their back side at the
// edge of the fitted cells' margins.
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
