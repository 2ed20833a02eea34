#pragma once
// The records the stages of `run` exchange (a face of a stage's output, a vertex a stage made),
// and the in-core mesh of a list of face records: what a cluster, the band and the verification
// of the written file each load and count.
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

/// The local mesh of a list of face records: vertices in ascending global id (so the lowest local
/// id is the lowest global id), positions, colours and quality read from `mesh`, or for ids at or
/// above its vertex count from `created` (vertices the clusters made).
struct LocalMesh {
  IndexedMesh mesh;
  std::vector<uint32_t> global_vertex;   // per local vertex
  std::vector<uint32_t> global_face;     // per local face (record index, ghost bit cleared)
  std::vector<uint8_t> ghost;            // per local face
};
/// `attributes`: with the vertex attributes (run_attributes; a check that only counts needs none).
LocalMesh local_mesh(const MappedPly& mesh, const FaceRecord* records, std::size_t n,
                     const std::vector<NewVertex>* created = nullptr, const PropertyBlock* created_attributes = nullptr,
                     bool attributes = true);

/// The vertex attributes every stage of `run` carries: the input's, with provenance_layout's
/// input_index and created (set from the global id: the input vertex's, -1 for a made vertex),
/// or an empty layout when the input has no attributes (docs/attributes.md).
PropertyBlock run_attributes(const MappedPly& mesh);

/// Global ids of a clean result's vertices: its input vertex's global id, or kNewVertex | k for
/// the k-th vertex appended to `created` — patch vertices, and split copies (the first result
/// vertex standing for an input vertex keeps its id).
/// `created_attributes` (run_attributes' layout, when the result has attributes) gets theirs: a
/// split copy's are its source's, a made vertex's clean's rule's, marked created.
std::vector<uint32_t> result_vertex_ids(const CleanResult& r, const std::vector<uint32_t>& global_vertex,
                                        std::vector<NewVertex>& created, PropertyBlock* created_attributes = nullptr);

/// Counting rules shared by the input diagnosis and the output verification: a face counts in
/// its owner; a vertex in the owner of its lowest-indexed face (every face at a vertex is visible
/// wherever one of them is owned); a pair of intersecting faces in the owner of the lower one.
std::vector<uint8_t> counted_vertices(const LocalMesh& local);
uint64_t counted_pairs(const LocalMesh& local, const std::vector<std::pair<uint32_t, uint32_t>>& pairs);

}  // namespace gravifix
