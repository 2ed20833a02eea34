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

/// Reads a PLY file into memory. Every scalar vertex property besides x y z, colour and `quality`
/// (normals, confidence, texture coordinates, custom fields) is in mesh.vertex_properties, every
/// scalar face property besides the corners and `filled` in mesh.face_properties, as the file's
/// bytes with their names and types (only byte-swapped from a big-endian file); list properties
/// other than the corners and elements other than vertex and face are not kept. A path ending in
/// .stl or .obj (any case) is read as binary/ascii STL or Wavefront OBJ (docs/formats.md).
/// \throw PlyError (malformed file: element and line / byte offset), IoError (cannot open).
Mesh read_ply(const std::string& path, ReadReport* report = nullptr);

/// Writes `mesh` as binary little-endian PLY: float coordinates (double when
/// mesh.double_precision), uchar rgba when it has colours, float `quality` when mesh.quality is
/// set, the vertex_properties (raw, in order), and, when `orig_index` is given (one per vertex),
/// the vertex property `int orig_index` (in place of one among the vertex_properties); per face
/// the corners, `uchar filled` when mesh.filled is set, and the face_properties.
/// The file is written under a temporary name and renamed when complete.
/// \throw std::invalid_argument (arrays of inconsistent sizes, a property block whose layout or
///        size is wrong or that repeats a name or uses one of the mesh's own), IoError (cannot write).
void write_ply(const std::string& path, const Mesh& mesh, const std::vector<uint32_t>* orig_index = nullptr);

}  // namespace gravifix::api
