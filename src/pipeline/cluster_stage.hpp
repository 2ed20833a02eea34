#pragma once
// Stage 3 of `run` (docs/run.md): clean the clusters, each on its own and in parallel. A
// cluster's mesh is its own faces plus the ghosts around them; faces within two rings of a vertex
// that another cluster's faces also use are frozen: the clean loop leaves them as they are and
// they go to the border band, cleaned after all clusters (stage 4, band_stage.hpp). The rest — the
// interior — is cleaned here, written at full resolution, and pre-simplified with the vertices it
// shares with the band locked.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "local_mesh.hpp"
#include "mesh/clean.hpp"
#include "partition.hpp"

namespace gravifix {

/// The face index of a band record for a face a cluster's clean made (FaceRecord::face of the
/// other band records is their input triangle).
constexpr uint32_t kMadeBandFace = 0x7FFFFFFFu;

/// Where the clusters' outputs go (one ChunkStore entry per cluster).
struct ClusterStores {
  ChunkStore* full;      // OutFace: the cleaned interior at full resolution
  ChunkStore* pre;       // OutFace: the pre-simplified interior
  ChunkStore* band;      // FaceRecord (face index, OutFace ids): frozen and deferred faces
  ChunkStore* rim;       // uint32 global ids: vertices shared by the interior and the band
  ChunkStore* created;   // NewVertex
  ChunkStore* native;    // pairs of uint32 global ids: the counted boundary edges of the input
  /// Per NewVertex, its attributes (run_attributes' stride), when the input has vertex attributes.
  ChunkStore* created_attributes = nullptr;
  /// Per face of `full` and of `pre`, its source input triangle (kNoSourceFace for a face cleaning
  /// or simplification made or changed), when the input has face attributes.
  ChunkStore* full_source = nullptr;
  ChunkStore* pre_source = nullptr;
};

struct ClusterPlan {
  bool single = false;           // the only cluster: the complete clean (components, verification)
  uint32_t max_iterations = 10;
  double keep_ratio = 1.0;       // pre-simplify the interior to this fraction of its vertices (1: not)
};

/// What one cluster found and did, for the log and the aggregate status string.
struct ClusterSummary {
  uint32_t cluster = 0;
  uint64_t owned_faces = 0, ghost_faces = 0, frozen_faces = 0;
  MeshDiagnosis input;             // scoped: each element counted in exactly one cluster
  uint64_t input_intersecting_pairs = 0;  // scoped the same way
  std::vector<std::pair<uint32_t, uint32_t>> input_boundary;  // counted boundary edges, global ids
  CleanLog clean;                  // the cluster's clean log (its own faces and ghosts)
  uint64_t interior_faces = 0, band_faces = 0, created_vertices = 0, rim_vertices = 0;
  uint64_t handed_open_hole_faces = 0;  // input faces around a created hole its clean left open, to the band
  uint64_t pre_vertices_in = 0, pre_vertices_out = 0, pre_faces = 0;
  bool pre_skipped_not_manifold = false;
  uint64_t pre_context_faces = 0;      // the cluster's other faces its pre-simplification's guard saw
  uint64_t pre_rim_vertex_copies = 0;  // rim vertices with several fans in the interior (locked_fans.hpp)
  uint64_t pre_guarded_faces = 0;      // faces the intersection guard watched in a rerun (0: none needed)
  uint64_t pre_guard_rejections = 0;
  /// The interior's input faces (not filled), proved free of intersections with each other and
  /// with every face the cluster saw, when its clean loop converged (0: not proved); and the sum
  /// of their face_geometry_hash (proven_faces.hpp), which the stitch checks.
  uint64_t proven_faces = 0, proven_hash = 0;
  double seconds_load = 0, seconds_diagnose = 0, seconds_clean = 0, seconds_simplify = 0;
};

ClusterSummary process_cluster(const MappedPly& mesh, const Partition& part, uint32_t cluster,
                               const ClusterPlan& plan, const ClusterStores& out);

/// What stage 3 leaves for the band and the stitch: the clusters' chunk stores and summaries, and
/// the scan's clean log as far as the clusters and the partition know it.
struct ClusterOutputs {
  std::unique_ptr<ChunkStore> full, pre, band, rim, created, native, created_attributes, full_source, pre_source;
  std::vector<ClusterSummary> summaries;
  std::vector<uint64_t> created_per_cluster;
  CleanLog log;
  double seconds = 0;
  ClusterStores stores() const {
    return {full.get(), pre.get(), band.get(), rim.get(), created.get(), native.get(), created_attributes.get(),
            full_source.get(), pre_source.get()};
  }
};

class RunReporter;
struct RunInput;

/// Stage 3: every cluster of `part` through process_cluster, `in_flight` at a time (each chunk
/// removed once read). Logs each cluster and sums their counts into ClusterOutputs::log.
ClusterOutputs clean_clusters(const RunInput& run, Partition& part, RunReporter& report);

}  // namespace gravifix
