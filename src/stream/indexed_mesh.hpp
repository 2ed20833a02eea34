#pragma once
// The in-memory triangle mesh every module exchanges: flat arrays, one entry per vertex or face.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gravifix {

struct IndexedMesh {
  std::vector<double> positions;    // x y z per vertex; exact copies of the file's float/double values
  std::vector<uint8_t> colors;      // r g b a per vertex, or empty when the mesh has no colour
  std::vector<float> quality;       // one per vertex, or empty
  std::vector<uint32_t> triangles;  // 3 vertex indices per face, counter-clockwise as in the file
  std::vector<uint8_t> face_flags;  // one per face, or empty (bit 0: face made by hole filling)
  bool double_precision = false;    // the file's coordinates need double (double, int32, uint32): write them as double

  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t face_count() const { return triangles.size() / 3; }
  bool has_colors() const { return !colors.empty(); }
};

}  // namespace gravifix
