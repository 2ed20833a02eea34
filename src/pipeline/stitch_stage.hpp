#pragma once
// Stage 5 of `run` (docs/run.md): stitch and write. Every stage's output is joined by global
// vertex id: components (the largest by area kept), the full-resolution clean mesh streamed to its
// file, and the stitched pre-simplified mesh the global QEM pass starts from.
#include <cstdint>
#include <string>
#include <vector>

#include "band_stage.hpp"
#include "proven_faces.hpp"

namespace gravifix {

struct StitchResult {
  // components of the stitched clean mesh
  uint64_t components = 0;
  std::vector<RemovedComponent> dropped;
  // the clean mesh as written
  uint64_t clean_vertices = 0, clean_faces = 0, filled_faces = 0;
  /// Native boundary edges in clean-mesh vertex ids (those whose ends survived), as (lower id,
  /// higher id), sorted.
  std::vector<std::pair<uint32_t, uint32_t>> native_edges;
  /// The faces of the clean file the clusters proved (their interiors' input faces, where the
  /// loop converged), and the sum of their geometry hashes: the clusters' sums less the faces of
  /// the components dropped here.
  ProvenFaces proven;
  // the global pass's input
  IndexedMesh stitched;
  std::vector<uint32_t> stitched_clean_index;  // per stitched vertex: its index in the clean mesh
  double seconds_components = 0, seconds_write = 0, seconds_stitch = 0;
};

/// Stage 5. The clean file is written cell by cell of the partition's kd cells (cluster c is cell
/// c), each cell's interior then its share of the band. Adds the components dropped to `clean`.
StitchResult stitch_and_write(const RunInput& run, const ClusterOutputs& clusters, const BandResult& band,
                              CleanLog& clean, RunReporter& report);

}  // namespace gravifix
