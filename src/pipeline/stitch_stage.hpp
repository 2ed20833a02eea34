#pragma once
// Stages 4-5 of `run`: the border band (every cluster's frozen faces) is cleaned on its own with
// the vertices it shares with the interiors locked; then everything is stitched by global vertex
// id: components (keep the largest by area), the full-resolution clean mesh streamed to its file,
// and the stitched pre-simplified mesh the global QEM pass starts from.
#include <cstdint>
#include <string>
#include <vector>

#include "cluster_stage.hpp"

namespace gravifix {

struct StitchResult {
  // band
  uint64_t band_faces = 0, band_rim_vertices = 0, band_frozen_faces = 0, band_created_vertices = 0;
  CleanLog band_clean;
  // components of the stitched clean mesh
  uint64_t components = 0;
  std::vector<RemovedComponent> dropped;
  // the clean mesh as written
  uint64_t clean_vertices = 0, clean_faces = 0, filled_faces = 0;
  /// Native boundary edges in clean-mesh vertex ids (those whose ends survived), as (lower id,
  /// higher id), sorted.
  std::vector<std::pair<uint32_t, uint32_t>> native_edges;
  // the global pass's input
  IndexedMesh stitched;
  std::vector<uint32_t> stitched_clean_index;  // per stitched vertex: its index in the clean mesh
  uint64_t peak_band = 0;  // the band's own peak resident set (take_stage_peak), bytes
  double seconds_band = 0, seconds_components = 0, seconds_write = 0, seconds_stitch = 0;
};

/// `cells`: the partition's kd cells (cluster c is cell c); the clean file is written cell by cell.
/// `recompute_normals`: the clean file's nx ny nz are its own area-weighted normals (added as
/// float when the input has none; 12 more bytes per clean vertex while it is written).
StitchResult stitch_and_write(const MappedPly& input, const KdCells& cells, uint32_t clusters, const ClusterStores& stores,
                              const std::vector<uint64_t>& created_per_cluster, uint32_t max_iterations,
                              const std::string& clean_path, const std::vector<std::string>& comments,
                              bool recompute_normals = false);

}  // namespace gravifix
