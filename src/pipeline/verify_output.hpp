#pragma once
// The check of a written clean mesh, in bounded memory: the file is partitioned again (without
// welding) and each cluster counts what it is responsible for (cluster_stage's counting rules);
// shells and boundary loops are joined globally. The same counts as `diagnose --intersections`.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mesh/diagnose.hpp"

namespace gravifix {

struct OutputCheck {
  MeshDiagnosis diagnosis;
  uint64_t intersecting_pairs = 0;
  uint64_t native_edges = 0, native_edges_missing = 0;  // natives that are not boundary edges now
  uint32_t clusters = 0;
  double seconds = 0;
};

/// Connected groups of edges (boundary loops, when the edges are a mesh's boundary edges).
uint64_t count_edge_loops(const std::vector<std::pair<uint32_t, uint32_t>>& edges);

/// `native_edges`: (lower id, higher id) vertex ids of the file that must be boundary edges.
OutputCheck verify_mesh_file(const std::string& path, uint32_t clusters, const std::string& folder,
                             const std::vector<std::pair<uint32_t, uint32_t>>& native_edges);

}  // namespace gravifix
