#pragma once
// The in-memory triangle mesh every module exchanges: flat arrays, one entry per vertex or face.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "property_block.hpp"

namespace gravifix {

struct IndexedMesh {
  std::vector<double> positions;    // x y z per vertex; exact copies of the file's float/double values
  std::vector<uint8_t> colors;      // r g b a per vertex, or empty when the mesh has no colour
  std::vector<float> quality;       // one per vertex, or empty
  std::vector<uint32_t> triangles;  // 3 vertex indices per face, counter-clockwise as in the file
  std::vector<uint8_t> face_flags;  // one per face, or empty (bit 0: face made by hole filling)
  bool double_precision = false;    // the file's coordinates need double (double, int32, uint32): write them as double
  /// The file's other scalar vertex properties (normals, confidence, texture_u, ...), raw, or empty.
  PropertyBlock attributes;
  /// The file's scalar face properties beyond the corner list, raw, or empty.
  PropertyBlock face_attributes;

  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t face_count() const { return triangles.size() / 3; }
  bool has_colors() const { return !colors.empty(); }
  /// Face f's three corners have finite coordinates. A face at a NaN/Inf vertex is no part of the
  /// surface: `clean` removes it, distances (`compare`, level errors) leave it out.
  bool finite_face(std::size_t f) const {
    for (int k = 0; k < 3; ++k) {
      const double* p = &positions[3 * std::size_t(triangles[3 * f + k])];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) return false;
    }
    return true;
  }
};

}  // namespace gravifix
