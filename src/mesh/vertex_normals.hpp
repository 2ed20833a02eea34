#pragma once
// Area-weighted vertex normals, for the vertices cleaning makes (their normal is the surface's,
// not a blend of their loop's) and for `--recompute-normals` (every vertex of a written mesh).
#include <cstdint>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// Writes the unit area-weighted normal (the sum of the corner faces' cross products, which are
/// twice their area times their unit normals, scaled to length 1) into nx ny nz of
/// mesh.attributes for the vertices `which` marks (every vertex when null). A vertex whose faces
/// sum to zero (none, or all degenerate) keeps its value. Does nothing when the mesh has no
/// floating-point nx ny nz.
void recompute_normals(IndexedMesh& mesh, const std::vector<uint8_t>* which = nullptr);

/// Adds float nx ny nz to mesh.attributes when it has none (zeros; recompute_normals fills them).
void add_normal_attributes(IndexedMesh& mesh);

}  // namespace gravifix
