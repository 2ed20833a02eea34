#pragma once
// Streaming binary little-endian PLY writer. Output goes to "<path>.tmp.<pid>" and is renamed onto
// `path` only when complete, so a failure never leaves a half-written file under the final name.
#include <cstdint>
#include <string>
#include <vector>

#include "indexed_mesh.hpp"

namespace gravifix {

struct ExtraVertexInt {
  std::string name;                 // e.g. "orig_index"
  const std::vector<int32_t>* values;  // one per vertex
};

struct WriteOptions {
  bool write_colors = true;          // when the mesh has colours
  bool write_quality = true;         // when the mesh has quality
  bool write_face_flags = true;      // when the mesh has face flags ("property uchar filled")
  std::vector<std::string> comments;
  std::vector<ExtraVertexInt> extra_vertex_ints;
};

/// Writes `mesh` as binary little endian PLY: float coordinates (double when
/// mesh.double_precision), uchar rgba colour when present. Throws IoError.
void write_ply(const std::string& path, const IndexedMesh& mesh, const WriteOptions& options = {});

/// Writes ascii PLY (for tests and small exchange files). Same atomic rename.
void write_ply_ascii(const std::string& path, const IndexedMesh& mesh, const WriteOptions& options = {});

}  // namespace gravifix
