#pragma once
/// \file gravifix/io.hpp
/// PLY in and out (ascii and binary, either byte order, any scalar type; polygons are
/// fan-triangulated).
#include <cstdint>
#include <string>
#include <vector>

#include "mesh.hpp"

namespace gravifix::api {

/// What the reader dropped or changed on the way into the mesh arrays.
struct ReadReport {
  uint64_t polygons_triangulated = 0;  // faces with more than 3 corners, fan-triangulated
  uint64_t faces_too_short = 0;        // faces with fewer than 3 corners, dropped
  uint64_t invalid_faces = 0;          // faces with a negative or out-of-range index, dropped
  uint64_t nonfinite_vertices = 0;     // vertices with a NaN or Inf coordinate (kept)
};

/// Reads a PLY file into memory. Normals and unknown properties are not kept. A path ending in
/// .stl or .obj (any case) is read as binary/ascii STL or Wavefront OBJ (docs/formats.md).
/// \throw PlyError (malformed file: element and line / byte offset), IoError (cannot open).
Mesh read_ply(const std::string& path, ReadReport* report = nullptr);

/// Writes `mesh` as binary little-endian PLY: float coordinates (double when
/// mesh.double_precision), uchar rgba when it has colours, `uchar filled` when mesh.filled is set,
/// and, when `orig_index` is given (one per vertex), the vertex property `int orig_index`.
/// The file is written under a temporary name and renamed when complete.
/// \throw std::invalid_argument (arrays of inconsistent sizes), IoError (cannot write).
void write_ply(const std::string& path, const Mesh& mesh, const std::vector<uint32_t>* orig_index = nullptr);

}  // namespace gravifix::api
