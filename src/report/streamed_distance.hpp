#pragma once
// Distances from points to the surface of a mesh that stays on disk: the PLY's faces are read in
// blocks (as `run` writes its clean mesh, cluster by cluster, so a block is compact in space), each
// block gets its own distance index, and each point keeps a running minimum. Points are taken in
// runs of consecutive ones (a picture's pixels, spatially coherent) with a box each: a run whose
// box is farther from a block's box than its largest minimum is not looked at, nor a point farther
// from it than its own minimum. Memory: one block, the points and 4 bytes per vertex of the file.
#include <cstdint>
#include <string>
#include <vector>

namespace gravifix::report {

struct FileDistances {
  std::vector<double> distance;  // per point; infinity when the file has no surface
  double diagonal = 0;           // of the surface's bounding box (as surface_diagonal)
};

/// The distance from each point (xyz per point) to the surface (faces with three finite corners)
/// of the PLY at `path`. An ascii file is spilled to binary in `temp_dir` first. Throws PlyError /
/// IoError naming the file.
/// `bound`, when given (one per point): a distance the answer is known not to exceed (a point of
/// a level is at most as far as its face's nearest corner, a vertex of the surface); blocks
/// farther away are then not searched for it, and it is the answer when no block comes closer.
FileDistances distances_to_file_surface(const std::string& path, const std::vector<double>& points,
                                        const std::string& temp_dir, std::size_t block_faces = 500000,
                                        const std::vector<double>* bound = nullptr);

}  // namespace gravifix::report
