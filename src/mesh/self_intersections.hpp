#pragma once
// Self-intersection search: Embree's BVH collision query (rtcCollide) on conservatively rounded
// float boxes proposes candidate face pairs; the exact test of triangle_intersection decides.
#include <cstdint>
#include <utility>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

struct SelfIntersectionResult {
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // face index pairs (a < b), sorted
  uint64_t candidate_pairs = 0;                      // pairs proposed by the BVH
  /// False when the candidates passed the cap: then `pairs` is empty (nothing was decided) and
  /// `candidate_pairs` is more than the cap (how many were seen before the search stopped).
  bool complete = true;
};

/// Every pair of faces of `mesh` that meet other than at a shared vertex or edge (see
/// faces_intersect_improperly). Faces with out-of-range indices are ignored. Deterministic:
/// the result is sorted whatever the thread count.
SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh);

/// The same, but stops without deciding any pair when more than `candidate_cap` pairs of faces
/// have overlapping boxes (0: no cap). Time and memory stay O(F + cap) for F faces however the
/// faces overlap, where the exact count is quadratic when every face crosses every other (a
/// triangle soup). Whether the cap is passed does not depend on the thread count.
SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh, uint64_t candidate_cap);

/// The pairs of find_self_intersections(mesh) with at least one face f that has open[f] != 0
/// (one flag per face), found without testing any pair of two closed faces: for a caller that has
/// proved the closed faces free of each other (`run`'s verification, docs/run.md). Costs about
/// what the search of the open faces alone costs, plus the boxes of every face.
SelfIntersectionResult find_self_intersections_touching(const IndexedMesh& mesh, const std::vector<uint8_t>& open);

/// The cap `diagnose --intersections` and `clean` use for a mesh of `faces` faces:
/// 2^21 + 64 per face. A scanned surface has 6 to 8 candidate pairs per face (its faces' boxes
/// overlap their neighbours' and little else: 5.6 to 7.8 on the 15 meshes of ../shared/data), so
/// only a soup reaches it.
uint64_t intersection_candidate_cap(uint64_t faces);

}  // namespace gravifix
