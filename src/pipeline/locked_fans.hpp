#pragma once
// A piece of a manifold mesh cut along cell walls (a cluster's interior, a cell of the stitched
// mesh) is manifold everywhere but at its wall vertices: the surface can leave the piece and come
// back at one vertex, whose faces in the piece then form two or more fans. QEM needs a manifold,
// so such a piece used to be left at full resolution, and its vertices went to the global pass as
// they were (28 of the 137 pieces of the 71M-face bunny refinement: the global pass got 1.79M
// vertices for a plan of 1.1M, and its peak grew with them). The wall vertices are locked (they
// never move), so each extra fan can take a copy of its vertex, locked as well, and the copies map
// back to the one vertex when the piece's result is put back.
#include <cstdint>
#include <optional>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// Gives every fan but the first of each locked vertex of `m` with more than one fan its own copy
/// of the vertex (position, colour, quality and attributes copied; `locked` extended with 1), and
/// re-points that fan's corners to it. Returns, per copy (vertex m.vertex_count() before + i), the
/// vertex it copies; std::nullopt, and `m` unchanged, when a vertex that is not locked has more
/// than one fan (the piece is not what a wall cut makes of a manifold).
std::optional<std::vector<uint32_t>> split_locked_fans(IndexedMesh& m, std::vector<uint8_t>& locked);

/// What QEM needs of a piece: std::nullopt when an edge is not manifold or not consistently wound,
/// else split_locked_fans (no copies when every vertex has one fan).
std::optional<std::vector<uint32_t>> manifold_with_locked_copies(IndexedMesh& m, std::vector<uint8_t>& locked);

}  // namespace gravifix
