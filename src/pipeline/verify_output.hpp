#pragma once
// The check of a written clean mesh, in bounded memory: the file is partitioned again (without
// welding) and each cluster counts what it is responsible for (cluster_stage's counting rules);
// shells and boundary loops are joined globally. The same counts as `diagnose --intersections`.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mesh/diagnose.hpp"
#include "proven_faces.hpp"

namespace gravifix {

struct OutputCheck {
  MeshDiagnosis diagnosis;
  uint64_t intersecting_pairs = 0;
  uint64_t native_edges = 0, native_edges_missing = 0;  // natives that are not boundary edges now
  uint32_t clusters = 0;
  /// Faces whose pairs with each other were taken as proven (0: every pair was searched), and
  /// whether the file's faces gave the proof's checksum (false: searched again in full).
  uint64_t proven_faces = 0;
  bool proof_matched = false;
  double seconds = 0;
};

/// Connected groups of edges (boundary loops, when the edges are a mesh's boundary edges).
uint64_t count_edge_loops(const std::vector<std::pair<uint32_t, uint32_t>>& edges);

/// `native_edges`: (lower id, higher id) vertex ids of the file that must be boundary edges.
/// `proven`: faces of the file already proved free of each other (null: none). Their pairs with
/// each other are not searched; every other check covers every face. The proof is taken only when
/// the file's proven faces, read back, give its count and checksum; otherwise the file is checked
/// again with every pair searched.
OutputCheck verify_mesh_file(const std::string& path, uint32_t clusters, const std::string& folder,
                             const std::vector<std::pair<uint32_t, uint32_t>>& native_edges,
                             const ProvenFaces* proven = nullptr);

}  // namespace gravifix
