#pragma once
// Distances between two triangle surfaces, the error metric of simplification: for each sample
// point of one mesh (its vertices and face centroids), the exact distance to the closest point of
// the other mesh, found with Embree's BVH point query (rtcPointQuery) on conservatively rounded
// boxes, the distance itself in double precision. Symmetric Hausdorff = max of both directions.
#include <cstdint>
#include <memory>
#include <vector>

#include "../stream/indexed_mesh.hpp"

namespace gravifix {

struct DistanceStats {
  double max = 0, mean = 0, rms = 0;
  uint64_t samples = 0;
};

struct SurfaceComparison {
  DistanceStats a_to_b;              // samples of A measured against B's surface
  DistanceStats b_to_a;
  double hausdorff = 0;              // max(a_to_b.max, b_to_a.max)
  double diagonal_a = 0;             // bounding-box diagonal of A (for percentages)
  std::vector<double> b_vertex_distance;  // per vertex of B: distance to A's surface
};

/// A BVH over a surface, built once for many queries. The mesh must outlive the index.
class SurfaceIndex {
 public:
  explicit SurfaceIndex(const IndexedMesh& mesh);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;
  /// Closest distance from each point (xyz per point); infinity when there are no faces or, with
  /// `limit` (one per point), when nothing is within the limit.
  std::vector<double> distances(const std::vector<double>& points, const std::vector<double>* limit = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Closest distance from every point (xyz per point) to the surface `mesh`; infinity when the
/// mesh has no faces.
std::vector<double> distances_to_surface(const IndexedMesh& mesh, const std::vector<double>& points);

/// Compares A and B both ways (samples: every vertex and every face centroid).
SurfaceComparison compare_surfaces(const IndexedMesh& a, const IndexedMesh& b);

}  // namespace gravifix
