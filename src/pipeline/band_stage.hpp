#pragma once
// Stage 4 of `run` (docs/run.md): the border band. Every cluster's frozen and deferred faces are
// cleaned together, once, with the interior faces at the band's rim as frozen ghosts (so the band
// sees whole fans at its rim vertices and may change every band face). The vertices the clusters
// and the band created get their global ids here: after the input's, cluster by cluster, then
// the band's.
#include <cstdint>
#include <unordered_set>
#include <vector>

#include "cluster_stage.hpp"

namespace gravifix {

class RunReporter;
struct RunInput;

struct BandResult {
  uint64_t faces = 0, rim_vertices = 0, frozen_faces = 0, created_vertices = 0;
  CleanLog clean;
  /// Every vertex the clusters and the band made: global id = input vertex count + index.
  std::vector<NewVertex> created;
  PropertyBlock created_attributes;    // theirs, when the input has vertex attributes (run_attributes)
  std::vector<uint64_t> cluster_base;  // per cluster, then the band: the index in `created` of its first vertex
  /// The cleaned band's faces, grouped by the kd cell of their centroid (cell c's are
  /// [cell_start[c], cell_start[c + 1])). Their vertex ids are those of a cluster's output, the
  /// band counting as cluster number `clusters` (global_id resolves them).
  std::vector<OutFace> out;
  std::vector<uint32_t> out_source;    // per `out` face, its input triangle or kNoSourceFace (input face attributes only)
  std::vector<std::size_t> cell_start;
  std::vector<uint32_t> native;        // native half-edges a pinch exposed in the band, ids as in `out`
  std::unordered_set<uint64_t> unnative;  // edges (global ids) of faces the band removed at pinches
  double seconds = 0;
  uint64_t peak = 0;  // the band's own peak resident set (take_stage_peak), bytes
};

/// The global id of vertex id `id` of cluster `cluster`'s output (OutFace::kNewVertex marks a
/// created one).
inline uint32_t global_id(const BandResult& band, uint64_t input_vertices, uint32_t id, uint32_t cluster) {
  return (id & OutFace::kNewVertex)
             ? static_cast<uint32_t>(input_vertices + band.cluster_base[cluster] + (id & ~OutFace::kNewVertex))
             : id;
}

/// Stage 4. `cells`: the partition's kd cells (cluster c is cell c). Adds the band's clean
/// counts to `clean`.
BandResult clean_band(const RunInput& run, const KdCells& cells, const ClusterOutputs& clusters, CleanLog& clean,
                      RunReporter& report);

}  // namespace gravifix
