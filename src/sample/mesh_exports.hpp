#pragma once
// A mesh written as STL or OBJ, as other tools write them: the inputs of the format tests and the
// read benchmark (docs/formats.md). Not part of the runtime library. Values are written so that
// reading them back gives the same floats (shortest round-trip decimal for text).
#include <string>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// Binary STL: one facet per triangle (normal from the corners, float), attribute bytes 0.
void write_stl_binary(const std::string& path, const IndexedMesh& mesh);
/// Ascii STL ("solid" ... "endsolid") of the same facets.
void write_stl_ascii(const std::string& path, const IndexedMesh& mesh);

struct ObjExportOptions {
  bool colors = true;          // "v x y z r g b" (0..1) when the mesh has colour
  bool relative_indices = false;  // negative (relative) face indices instead of 1-based ones
  bool normals = true;         // one "vn" per vertex and "f a//a ..." when the mesh has nx ny nz
};
/// Wavefront OBJ: "v" lines in vertex order, "f a b c" per triangle.
void write_obj(const std::string& path, const IndexedMesh& mesh, const ObjExportOptions& options = {});

}  // namespace gravifix
