#pragma once
/// \file gravifix/mesh.hpp
/// The triangle mesh every public gravifix call takes and returns: flat arrays, one entry per
/// vertex or face, in the units of the scan (gravifix never rescales coordinates).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gravifix::api {

struct Mesh {
  /// x y z per vertex, in the scan's units. A PLY's float values are kept exactly (float -> double).
  std::vector<double> positions;
  /// 3 vertex indices per face, counter-clockwise seen from outside (the PLY's order).
  std::vector<uint32_t> triangles;
  /// r g b a per vertex (0-255), or empty when the mesh has no colour.
  std::vector<uint8_t> colors;
  /// One per face, or empty: 1 on faces `clean` made by filling a hole that cleaning opened
  /// (the `filled` face property of the PLY files gravifix writes), else 0.
  std::vector<uint8_t> filled;
  /// Write the coordinates as double (the input had double or 32-bit integer coordinates, which a
  /// float cannot hold exactly); false writes float.
  bool double_precision = false;

  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t face_count() const { return triangles.size() / 3; }
};

}  // namespace gravifix::api
