#pragma once
// Distances between two triangle surfaces, the error metric of simplification: for each sample
// point of one mesh (its surface vertices and face centroids), the exact distance to the closest
// point of the other mesh, found with Embree's BVH point query (rtcPointQuery) on conservatively
// rounded boxes, the distance itself in double precision. Symmetric Hausdorff = max of both
// directions. The surface is the faces whose three corners are finite (IndexedMesh::finite_face):
// a vertex no such face uses (unreferenced, NaN/Inf, or only at faces with a NaN/Inf corner) is no
// sample and does not count for the bounding box, and a face with a NaN/Inf corner is not searched.
#include <cstdint>
#include <memory>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

struct DistanceStats {
  double max = 0, mean = 0, rms = 0;
  uint64_t samples = 0;
};

struct SurfaceComparison {
  DistanceStats a_to_b;              // samples of A measured against B's surface
  DistanceStats b_to_a;
  double hausdorff = 0;              // max(a_to_b.max, b_to_a.max)
  double diagonal_a = 0;             // bounding-box diagonal of A's surface vertices (for percentages)
  std::vector<double> b_vertex_distance;  // per vertex of B: distance to A's surface (0 off B's surface)
};

/// A BVH over a surface, built once for many queries. The mesh must outlive the index.
class SurfaceIndex {
 public:
  explicit SurfaceIndex(const IndexedMesh& mesh);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;
  /// Closest distance from each point (xyz per point); infinity when there are no finite faces or, with
  /// `limit` (one per point), when nothing is within the limit.
  std::vector<double> distances(const std::vector<double>& points, const std::vector<double>* limit = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Closest distance from every point (xyz per point) to the surface `mesh`; infinity when the
/// mesh has no face with finite corners.
std::vector<double> distances_to_surface(const IndexedMesh& mesh, const std::vector<double>& points);

/// Per vertex: 1 when a face with three finite corners uses it (a vertex of the surface), else 0.
std::vector<uint8_t> surface_vertices(const IndexedMesh& mesh);
/// Faces with three finite corners: 0 means the mesh has no surface to measure.
std::size_t surface_face_count(const IndexedMesh& mesh);
/// Bounding-box diagonal of the surface vertices (0 without any).
double surface_diagonal(const IndexedMesh& mesh);

/// Compares A and B both ways (samples: every surface vertex and every finite face's centroid).
/// A mesh without surface has no samples, and the other's samples are at infinity from it.
SurfaceComparison compare_surfaces(const IndexedMesh& a, const IndexedMesh& b);

/// compare_surfaces(a, b) for one A and several B (a clean mesh and its levels): A's index is
/// built once, and A's samples are measured in blocks instead of being held all at once. The
/// results are those of compare_surfaces, bit for bit. `a` must outlive it.
class SurfaceComparer {
 public:
  /// `block_samples`: how many of A's samples are measured at a time (24 bytes each).
  explicit SurfaceComparer(const IndexedMesh& a, std::size_t block_samples = std::size_t(1) << 20);
  SurfaceComparison compare(const IndexedMesh& b) const;

 private:
  const IndexedMesh& a_;
  SurfaceIndex index_;
  double diagonal_ = 0;
  std::size_t block_;
};

}  // namespace gravifix
