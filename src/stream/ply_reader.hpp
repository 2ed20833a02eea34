#pragma once
// Memory-mapped PLY reader. Binary vertex records are read in place by stride (in parallel);
// faces in one sequential pass. Ascii bodies are parsed with std::from_chars; an ascii file larger
// than ReadOptions::ascii_spill_bytes is first converted into a binary spill file that is mapped.
#include <cstdint>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"
#include "ply_header.hpp"

namespace gravifix {

struct ReadOptions {
  /// Throw on a face index that is negative or >= vertex count instead of counting and dropping it.
  bool strict_indices = false;
  /// Ascii bodies at least this large are spilled to binary once before parsing (0: always).
  uint64_t ascii_spill_bytes = uint64_t(256) << 20;
  /// Folder for spill files; empty means $TMPDIR or /tmp.
  std::string temp_dir;
  /// An STL or OBJ is converted to this path and the PLY is left there once read (for `batch`:
  /// its run child then maps it instead of converting again); empty: a spill removed after the read.
  std::string keep_converted;
};

/// What the reader saw that is not in the mesh arrays.
struct ReadStats {
  uint64_t file_bytes = 0;
  uint64_t polygons_triangulated = 0;  // faces with more than 3 corners, fan-triangulated
  uint64_t faces_too_short = 0;        // faces with fewer than 3 corners, dropped
  uint64_t invalid_faces = 0;          // faces with a negative or out-of-range index, dropped
  uint64_t nonfinite_vertices = 0;     // vertices with a NaN or Inf coordinate (kept, flagged here)
  bool has_face_element = false;       // a "face" element exists (it may have zero records)
  bool has_colors = false;
  bool has_normals = false;
  bool spilled = false;                // ascii body was converted to a binary spill file first
  const char* converted_from = nullptr;  // "STL" or "OBJ" when the input was converted (mesh_formats.hpp)
};

struct PlyData {
  PlyHeader header;
  IndexedMesh mesh;
  ReadStats stats;
  std::vector<RawElement> extra_elements;  // elements other than vertex and face, in file order
};

/// Reads only the header (maps the file, parses, unmaps). Throws PlyError / IoError.
/// An STL or OBJ file (by its extension) gives the counts it declares (mesh_formats.hpp).
PlyHeader read_ply_header(const std::string& path);

/// Reads the whole mesh. Throws PlyError naming the file, element and line/byte offset of the
/// first problem, and IoError when the file cannot be opened. Declared counts that cannot fit in
/// the file are refused before any allocation. An STL or OBJ file (by its extension) is converted
/// into a binary spill first (mesh_formats.hpp; in options.temp_dir, removed afterwards).
PlyData read_ply(const std::string& path, const ReadOptions& options = {});

/// The elements other than vertex and face of a binary body (`data`: the whole file), little
/// endian. Throws PlyError when the body is shorter than the header declares.
std::vector<RawElement> read_extra_elements(const char* data, std::size_t size, const PlyHeader& header,
                                            const std::string& file);

/// Converts an ascii PLY body into a binary_little_endian PLY with the same elements and
/// properties, streaming (bounded memory). Throws PlyError on malformed input.
void convert_ascii_to_binary(const std::string& ascii_path, const std::string& binary_path);

}  // namespace gravifix
