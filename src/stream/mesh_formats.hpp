#pragma once
// Inputs other than PLY: binary and ascii STL, Wavefront OBJ. Each is streamed once into a binary
// little-endian PLY spill (a temporary file) that the PLY readers then take as they take a PLY, so
// every command and the out-of-core pipeline read STL and OBJ with no code of their own, and a
// mesh read from either is the mesh its PLY would give (docs/formats.md). Output stays PLY.
//
// What the spill holds:
//  - STL: a triangle soup welded as `clean` welds (identical finite coordinates, -0.0 == +0.0, are
//    one vertex, numbered in order of first appearance; NaN/Inf corners are never welded); float
//    coordinates. The facet normals and the attribute bytes are not read: STL has no colour.
//  - OBJ: `v x y z [w]` and the colour extension `v x y z r g b [a]` (0..1 floats, or 0..255 when
//    some value exceeds 1) as red green blue [alpha] uchar; faces `f` with `v`, `v/vt`, `v//vn`,
//    `v/vt/vn` corners, negative (relative) indices; texture coordinates as the vertex properties
//    texture_u texture_v (float) when faces refer to `vt`: a vertex whose corners refer to several
//    different texture coordinates is split into one copy per coordinate (a seam); normals as
//    nx ny nz (float) when faces refer to `vn`: a vertex's normal is the one its corners name, or
//    the unit mean of several. Polygons are written as PLY polygons (the reader fan-triangulates
//    them from their first corner); polygons of more than 255 corners are fanned here. Groups,
//    materials, lines, points and curves are not read. Coordinates are float when every coordinate's text is what a writer of floats
//    prints (at most 9 significant digits; the nearest float rounds to the text at its digits, or
//    prints back as it in the shortest form), else double (obj_input.cpp, fits_float).
#include <cstdint>
#include <filesystem>
#include <string>

#include "ply_header.hpp"

namespace gravifix {

enum class MeshFormat { ply, stl, obj };

/// The format a file name says (its extension, any case): .stl, .obj, anything else PLY.
MeshFormat mesh_format_of(const std::string& path);
const char* to_string(MeshFormat f);
/// A name the folder-walking commands (diagnose, batch) take as a mesh: *.ply, *.stl, *.obj.
bool is_mesh_file_name(const std::filesystem::path& p);

struct ConvertOptions {
  /// A face index that is zero, before the first vertex or past the last is an error (naming the
  /// line) instead of a face written with index -1 for the PLY reader to drop and count.
  bool strict_indices = false;
};

struct ConvertStats {
  uint64_t input_vertices = 0;    // STL: 3 per facet; OBJ: `v` lines
  uint64_t input_faces = 0;       // STL facets; OBJ `f` lines
  uint64_t vertices = 0;          // vertices written
  uint64_t faces = 0;             // face records written
  uint64_t welded = 0;            // STL corners that became an existing vertex
  uint64_t seam_copies = 0;       // OBJ vertices added at texture seams
  uint64_t large_polygons = 0;    // OBJ polygons of more than 255 corners, fanned here
  uint64_t normals_blended = 0;   // OBJ vertices whose corners name different normals (given their mean)
  bool texture_coordinates = false, colors = false, normals = false;
};

/// Streams the STL or OBJ `path` into a binary PLY at `ply_path` (written under a temporary name
/// and renamed when complete; nothing is left on failure). Throws PlyError naming `path` and the
/// line (ascii) or byte (binary STL) of the first problem, IoError when a file cannot be opened,
/// read or written, InputChangedError when `path` changed while it was read.
/// Memory: the vertices (24 B each, plus 4 B for colour, 8 B for texture coordinates, and for STL
/// a weld table of 4-8 B per vertex); faces go through a side file beside `ply_path`.
ConvertStats convert_to_ply(const std::string& path, MeshFormat format, const std::string& ply_path,
                            const ConvertOptions& options = {});

/// A PLY header with the counts `path` declares, without converting it: binary STL its facet
/// count (3 vertices each, before welding), ascii STL and OBJ from one pass counting lines.
/// For planning (disk space, memory); the spill's own header has the exact counts.
PlyHeader declared_header(const std::string& path, MeshFormat format);

}  // namespace gravifix
