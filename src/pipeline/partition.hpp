#pragma once
// Splitting a mapped mesh into clusters (see docs/run.md):
//   vertices go to the kd cell holding them, so identical coordinates meet and are welded there;
//   a face goes to the cell of its centroid (its owner);
//   a face is also a read-only ghost in every other cell whose reach (cell box united with the
//   boxes of the faces it owns) its box overlaps — so each cluster sees every face sharing a vertex
//   with its own faces, and every face that could intersect one of them.
// Memory: 4 bytes per vertex for the owner state and 4 for the shells' union-find while it runs
// (a bit per vertex after it, unless the owner state is kept), welds as a sparse list, plus the
// buffers; the face records go to per-cluster chunk files.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "chunk_store.hpp"
#include "kd_cells.hpp"
#include "vertex_bits.hpp"
#include "stream/mapped_ply.hpp"

namespace gravifix {

/// One face in a cluster's chunk: its index among the input's triangles and its (welded) global
/// vertex ids. The top bit of `face` marks a ghost.
struct FaceRecord {
  uint32_t face;
  uint32_t v[3];
  static constexpr uint32_t kGhost = 0x80000000u;
  bool ghost() const { return face & kGhost; }
  uint32_t index() const { return face & ~kGhost; }
};
static_assert(sizeof(FaceRecord) == 16);

/// Per-vertex owner state after partitioning.
constexpr uint32_t kVertexUnused = 0xFFFFFFFFu;  // no face uses it
constexpr uint32_t kVertexShared = 0xFFFFFFFEu;  // faces of two or more clusters use it

struct PartitionStats {
  uint64_t vertices = 0;
  uint64_t nonfinite_vertices = 0;
  uint64_t vertices_welded = 0;        // merged into an identical lower-id vertex
  uint64_t triangles = 0;              // kept, after triangulation
  FaceStreamStats faces;               // what the face stream saw (invalid, too short, polygons)
  uint64_t faces_at_nonfinite = 0;     // with a corner at a NaN/Inf vertex (kept: clean removes them)
  uint64_t ghost_records = 0;
  uint64_t shells = 0;                 // components of the faces through shared vertices
  /// With PartitionOptions::keep_largest_component: the other components, (faces, area), largest first.
  std::vector<std::pair<uint64_t, double>> dropped_components;
  /// Close components joined to the largest (PartitionOptions::join_tolerance_edges), as in core.
  uint64_t components_joined = 0, vertices_snapped = 0;
  uint64_t join_candidate_faces = 0;   // faces of the components looked at for joining
  uint64_t join_skipped_components = 0;  // not looked at: past join_max_faces or join_max_boundary_vertices
  double median_edge_length = 0, join_tolerance = 0;
  double seconds_vertices = 0, seconds_weld = 0, seconds_faces = 0;
};

struct Partition {
  std::unique_ptr<KdCells> cells;
  Box3 bounds;
  std::vector<uint32_t> vertex_owner;  // per input vertex: owning cluster, kVertexShared or kVertexUnused
                                       // (empty unless PartitionOptions::keep_vertex_owner)
  VertexBits shared;                   // per input vertex: faces of two or more clusters use it
  std::vector<uint64_t> owned_faces;   // per cluster
  std::unique_ptr<ChunkStore> chunks;  // FaceRecords per cluster, owned ones and ghosts in face order
  PartitionStats stats;
};

struct PartitionOptions {
  uint32_t clusters = 1;
  bool weld = true;                    // merge identical coordinates (off to diagnose an output as is)
  std::size_t buffer_bytes = std::size_t(64) << 20;  // for all chunk buffers together
  std::string name = "faces";          // chunk file prefix
  /// Keep only the largest component by area (after welding), after joining to it the components
  /// whose boundary edges land on its boundary edges (clean's rule and tolerance). The clusters
  /// cannot see whole components, so `run` decides this here when it splits a scan; a single
  /// cluster's clean does it itself.
  bool keep_largest_component = false;
  double join_tolerance_edges = 0.25;  // x the median edge length (of a sample); 0: no joining
  /// The other components are looked at for joining largest first while their faces add up to at
  /// most this (about 60 bytes each while joining); the rest are dropped unexamined.
  uint64_t join_max_faces = 2'000'000;
  /// And while their boundary vertices add up to at most this (largest components first).
  std::size_t join_max_boundary_vertices = 500'000;
  /// Keep the 4-byte owner state per vertex after partitioning; without it only `shared` stays.
  bool keep_vertex_owner = true;
};

/// Partitions `mesh` into at most options.clusters clusters; chunk files go to `folder`.
Partition partition_mesh(const MappedPly& mesh, const PartitionOptions& options, const std::string& folder);

}  // namespace gravifix
