#pragma once
// Stage 3 of `run`: one cluster, cleaned and pre-simplified on its own (run in parallel over the
// clusters). The cluster's mesh is its own faces plus the ghosts around them; faces within two
// rings of a vertex that another cluster's faces also use are frozen: the clean loop leaves them
// as they are and they go to the border band, cleaned after all clusters (band_stage). The rest —
// the interior — is cleaned here, written at full resolution, and pre-simplified with the vertices
// it shares with the band locked.
#include <cstdint>
#include <utility>
#include <vector>

#include "mesh/clean.hpp"
#include "partition.hpp"

namespace gravifix {

/// A face of a stage's output. Vertex ids are global input ids, or kNewVertex | k for the k-th
/// vertex this cluster created (inside a filled patch, or a copy made by splitting a vertex).
struct OutFace {
  uint32_t v[3];
  uint32_t filled;
  static constexpr uint32_t kNewVertex = 0x80000000u;
};
static_assert(sizeof(OutFace) == 16);

struct NewVertex {
  double p[3];
  uint8_t rgba[4];
  float quality;
};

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
};

/// The vertex attributes every stage of `run` carries: the input's, with provenance_layout's
/// input_index and created (set from the global id: the input vertex's, -1 for a made vertex),
/// or an empty layout when the input has no attributes.
PropertyBlock run_attributes(const MappedPly& mesh);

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
  uint64_t pre_guarded_faces = 0;      // faces the intersection guard watched in a rerun (0: none needed)
  uint64_t pre_guard_rejections = 0;
  double seconds_load = 0, seconds_diagnose = 0, seconds_clean = 0, seconds_simplify = 0;
};

ClusterSummary process_cluster(const MappedPly& mesh, const Partition& part, uint32_t cluster,
                               const ClusterPlan& plan, const ClusterStores& out);

/// The local mesh of a list of face records: vertices in ascending global id (so the lowest local
/// id is the lowest global id), positions, colours and quality read from `mesh`, or for ids at or
/// above its vertex count from `created` (vertices the clusters made).
struct LocalMesh {
  IndexedMesh mesh;
  std::vector<uint32_t> global_vertex;   // per local vertex
  std::vector<uint32_t> global_face;     // per local face (record index, ghost bit cleared)
  std::vector<uint8_t> ghost;            // per local face
};
LocalMesh local_mesh(const MappedPly& mesh, const FaceRecord* records, std::size_t n,
                     const std::vector<NewVertex>* created = nullptr, const PropertyBlock* created_attributes = nullptr);

/// Global ids of a clean result's vertices: its input vertex's global id, or kNewVertex | k for
/// the k-th vertex appended to `created` — patch vertices, and split copies (the first result
/// vertex standing for an input vertex keeps its id).
/// `created_attributes` (run_attributes' layout, when the result has attributes) gets their
/// attributes: a split copy's are its source's, a made vertex's clean's rule's, marked created.
std::vector<uint32_t> result_vertex_ids(const CleanResult& r, const std::vector<uint32_t>& global_vertex,
                                        std::vector<NewVertex>& created, PropertyBlock* created_attributes = nullptr);

/// Counting rules shared by the input diagnosis and the output verification: a face counts in
/// its owner; a vertex in the owner of its lowest-indexed face (every face at a vertex is visible
/// wherever one of them is owned); a pair of intersecting faces in the owner of the lower one.
std::vector<uint8_t> counted_vertices(const LocalMesh& local);
uint64_t counted_pairs(const LocalMesh& local, const std::vector<std::pair<uint32_t, uint32_t>>& pairs);

}  // namespace gravifix
