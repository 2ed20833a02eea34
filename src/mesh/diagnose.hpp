#pragma once
// Topology and geometry diagnostics of an indexed triangle mesh, in streaming-friendly passes over
// flat arrays (sorted packed edge keys, union-find over vertex ids and over face corners), so the
// 27M-triangle case fits in a few GB.
#include <cstdint>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

struct MeshDiagnosis {
  uint64_t vertices = 0;
  uint64_t faces = 0;
  uint64_t shells = 0;                  // connected components of faces through shared vertices
  uint64_t welded_shells = 0;           // the same once vertices with identical coordinates are one
                                        // (what clean's weld sees: 1 for an unwelded triangle soup)
  uint64_t boundary_edges = 0;          // edges used by exactly one face
  uint64_t boundary_loops = 0;          // connected groups of boundary edges
  uint64_t nonmanifold_edges = 0;       // edges used by more than two faces
  uint64_t nonmanifold_vertices = 0;    // vertices whose faces form more than one edge-connected fan
  uint64_t inconsistent_edges = 0;      // two-face edges traversed in the same direction by both faces
  uint64_t degenerate_faces = 0;        // repeated index, or corners exactly collinear (zero area)
  uint64_t repeated_index_faces = 0;    // of those, faces with a repeated index
  uint64_t duplicate_vertices = 0;      // vertices whose coordinates equal an earlier vertex's
  uint64_t duplicate_faces = 0;         // faces whose vertex set equals an earlier face's
  uint64_t unreferenced_vertices = 0;   // vertices no face uses
  uint64_t invalid_vertices = 0;        // vertices with a NaN or Inf coordinate
  int64_t euler_characteristic = 0;     // V - E + F over referenced vertices
  double area = 0;                      // total area of the faces
  double bbox_diagonal = 0;             // of the finite vertices
};

struct StepTiming {
  std::string step;
  double seconds = 0;
};

/// Restricts the counts to the part of a mesh one cluster is responsible for (the out-of-core
/// pipeline counts each element in exactly one cluster, see docs/run.md): a vertex-based count
/// (duplicate, non-manifold vertices) only for counted vertices, an edge-based count (boundary,
/// non-manifold, inconsistent edges) only for edges whose lower-id vertex is counted, a face-based
/// count (degenerate, duplicate faces, area) only for counted faces. Shells, loops, unreferenced
/// vertices and the Euler characteristic are left 0: they are global and the caller joins them.
struct DiagnoseScope {
  const std::vector<uint8_t>* counted_vertex = nullptr;
  const std::vector<uint8_t>* counted_face = nullptr;
  /// Receives every counted boundary edge as (from, to) in its face's direction.
  std::vector<std::pair<uint32_t, uint32_t>>* boundary_edges = nullptr;
  /// False: duplicate vertices are not searched (left 0), for a caller that counts them another
  /// way (`run` counts the welds of its partition); the search sorts every vertex.
  bool duplicate_vertices = true;
};

/// Adds the counts a DiagnoseScope restricts (per vertex, edge and face, and the area): summing
/// the scoped diagnoses of the parts gives the whole's. The global counts are left as they are.
inline void add_scoped_counts(MeshDiagnosis& a, const MeshDiagnosis& b) {
  a.boundary_edges += b.boundary_edges;
  a.nonmanifold_edges += b.nonmanifold_edges;
  a.nonmanifold_vertices += b.nonmanifold_vertices;
  a.inconsistent_edges += b.inconsistent_edges;
  a.degenerate_faces += b.degenerate_faces;
  a.repeated_index_faces += b.repeated_index_faces;
  a.duplicate_vertices += b.duplicate_vertices;
  a.duplicate_faces += b.duplicate_faces;
  a.area += b.area;
}

/// Whether diagnose_mesh would count no non-manifold edge, no inconsistent edge and no
/// non-manifold vertex (faces with a repeated index left out, as there): what QEM needs of its
/// input, at the cost of the edge map and the vertex fans alone.
bool is_oriented_manifold(const IndexedMesh& mesh);
/// The edge half of is_oriented_manifold: no edge with more than two faces, none wound twice the
/// same way (the vertices' fans not looked at).
bool has_oriented_manifold_edges(const IndexedMesh& mesh);

/// Computes every count of MeshDiagnosis. `timings`, when given, receives one entry per step.
/// Faces must have in-range indices (the reader drops the others and counts them).
MeshDiagnosis diagnose_mesh(const IndexedMesh& mesh, std::vector<StepTiming>* timings = nullptr,
                            const DiagnoseScope* scope = nullptr);

}  // namespace gravifix
