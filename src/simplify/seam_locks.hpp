#pragma once
// Texture seams in simplification. An OBJ vertex whose corners name several texture coordinates is
// split at the seam into copies at one position, one per coordinate (stream/mesh_formats.hpp): the
// two sides of the seam are then two chains of coincident vertices. Were a copy moved or removed
// on its own, the sides would no longer meet (the seam would tear open); the copies are locked
// together instead: none of them collapses, so every seam vertex keeps its position on both sides
// and the seam's edges stay as they are (the rest of the surface is simplified around them).
#include <cstdint>
#include <memory>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// Per vertex, 1 for a seam copy: a vertex with texture coordinates (texture_u texture_v, or s t)
/// at exactly the position of another vertex with different ones. Empty when there is none (a
/// mesh without texture coordinates, or a welded one, as `clean` writes).
std::vector<uint8_t> seam_vertices(const IndexedMesh& mesh);

/// The positions and faces of `mesh` with every seam copy's corners on one vertex of its position
/// (the lowest-indexed copy): what the checks for crossings and topology look at, since the two
/// sides of a seam touch along it, which is neither a crossing nor a boundary. Face i is face i
/// of `mesh`. Null when `seam` is empty (the mesh itself is what to check).
std::unique_ptr<IndexedMesh> seams_joined(const IndexedMesh& mesh, const std::vector<uint8_t>& seam);

}  // namespace gravifix
