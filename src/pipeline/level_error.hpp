#pragma once
// The error of each level against the clean mesh as written, in bounded memory: the clean file is
// read in blocks of faces (in file order, which `run` writes cluster by cluster, so blocks are
// compact in space). Per block: the distance from its samples to each level's surface, and from
// each level's face centroids to the block's surface (kept as a running minimum that starts at
// the centroid's distance to its nearest corner; points farther from the block's box than their
// current minimum are not queried). Level vertices are vertices
// of the clean mesh: their distance is 0 and they count as samples. As in compare_surfaces, the
// surfaces are the faces with three finite corners and the samples their vertices and centroids
// (an unreferenced vertex of the clean file is no sample and does not count for the diagonal).
#include <cstdint>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

struct LevelError {
  double max = 0;             // symmetric Hausdorff distance
  double mean_clean_to_level = 0, mean_level_to_clean = 0;
  double diagonal = 0;        // of the clean mesh's bounding box
  uint64_t clean_samples = 0, level_samples = 0;
  bool centroids_sampled = false;  // clean samples include face centroids, not only vertices
  double seconds = 0;         // this level's own searches: its index, the clean samples against it,
                              // its centroids against the clean blocks (not the shared reading)
  double max_percent() const { return diagonal > 0 ? 100 * max / diagonal : 0; }
  double mean_percent() const {
    return diagonal > 0 ? 100 * std::max(mean_clean_to_level, mean_level_to_clean) / diagonal : 0;
  }
};

/// `centroid_face_limit`: clean meshes with at most this many faces also sample face centroids.
/// `clean_ids`, when given (per level, per level vertex): its id in the clean file. A clean vertex
/// a level keeps (at the same position, on the level's surface) is at distance 0 from that level
/// and is not searched; the figures are the same as without it.
std::vector<LevelError> measure_level_errors(const std::string& clean_path, const std::vector<const IndexedMesh*>& levels,
                                             const std::string& temp_dir, uint64_t block_faces = 500000,
                                             uint64_t centroid_face_limit = 1000000,
                                             const std::vector<std::vector<uint32_t>>* clean_ids = nullptr);

}  // namespace gravifix
