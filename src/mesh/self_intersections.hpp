#pragma once
// Self-intersection search: Embree's BVH collision query (rtcCollide) on conservatively rounded
// float boxes proposes candidate face pairs; the exact test of triangle_intersection decides.
#include <cstdint>
#include <utility>
#include <vector>

#include "../stream/indexed_mesh.hpp"

namespace gravifix {

struct SelfIntersectionResult {
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // face index pairs (a < b), sorted
  uint64_t candidate_pairs = 0;                      // pairs proposed by the BVH
};

/// Every pair of faces of `mesh` that meet other than at a shared vertex or edge (see
/// faces_intersect_improperly). Faces with out-of-range indices are ignored. Deterministic:
/// the result is sorted whatever the thread count.
SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh);

}  // namespace gravifix
