#pragma once
// Distances between two triangle surfaces, the error metric of simplification: for each sample
// point of one mesh (its surface vertices and face centroids), the exact distance to the closest
// point of the other mesh, found with Embree's BVH point query (rtcPointQuery) on conservatively
// rounded boxes, the distance itself in double precision. Symmetric Hausdorff = max of both
// directions. The surface is the faces whose three corners are finite (IndexedMesh::finite_face):
// a vertex no such face uses (unreferenced, NaN/Inf, or only at faces with a NaN/Inf corner) is no
// sample and does not count for the bounding box, and a face with a NaN/Inf corner is not searched.
#include <chrono>
#include <cmath>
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
  /// The same for one point `p` (xyz). `hint`: a primitive found for a nearby point (UINT32_MAX for
  /// none), set to the one found here: its distance bounds this one's, so a walk over points in
  /// spatial order searches a small sphere each time. The result does not depend on the hint.
  double distance(const double* p, uint32_t& hint, double limit = INFINITY) const;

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

/// Where a SurfaceComparer's time went: A's index and samples once, then per compared B.
struct ComparerSeconds {
  double index = 0;    // A's BVH and its samples' spatial order (once for every B)
};
struct CompareSeconds {
  double b_index = 0;  // B's BVH
  double a_to_b = 0;   // A's samples against B
  double b_to_a = 0;   // B's samples against A
  double total() const { return b_index + a_to_b + b_to_a; }
};

/// compare_surfaces(a, b) for one A and several B (a clean mesh and its levels): A's index and
/// the spatial order of its samples are built once, and every query runs on all cores. Maxima are
/// those of compare_surfaces bit for bit; means and rms the same sums in another order (fixed,
/// whatever the thread count). `a` must outlive it.
class SurfaceComparer {
 public:
  /// `centroid_face_limit`: A's face centroids are samples only when A has at most this many
  /// faces (as measure_level_errors does for `run`); above it its samples are its surface vertices.
  explicit SurfaceComparer(const IndexedMesh& a, uint64_t centroid_face_limit = UINT64_MAX);
  ~SurfaceComparer();
  /// `b_in_a`, when given (one per vertex of B): the vertex of A each is a copy of (a level's
  /// original_index). A vertex of B at exactly its A vertex's position, a surface vertex of both, is
  /// at distance 0 both ways without a search; B's face centroids are searched only within their
  /// nearest such corner. The results are the same as without it.
  SurfaceComparison compare(const IndexedMesh& b, const std::vector<uint32_t>* b_in_a = nullptr,
                            CompareSeconds* seconds = nullptr) const;
  bool centroids_sampled() const { return centroids_; }
  uint64_t samples() const { return vertex_samples_.size() + face_samples_.size(); }
  const ComparerSeconds& seconds() const { return seconds_; }

 private:
  const IndexedMesh& a_;
  std::chrono::steady_clock::time_point start_;  // before the index: its build is timed too
  SurfaceIndex index_;
  double diagonal_ = 0;
  bool centroids_ = true;
  std::vector<uint8_t> a_surface_;        // per vertex of A: a surface vertex
  std::vector<uint32_t> vertex_samples_;  // A's surface vertices along a space-filling curve
  std::vector<uint32_t> face_samples_;    // A's finite faces by their first corner's place on it
  ComparerSeconds seconds_;
};

}  // namespace gravifix
