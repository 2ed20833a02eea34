#pragma once
// Streaming binary little-endian PLY writer. Output goes to "<path>.tmp.<pid>" and is renamed onto
// `path` only when complete, so a failure never leaves a half-written file under the final name.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"
#include "ply_header.hpp"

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
  /// Elements written after the faces as they are (the input's camera, material, ...), or null.
  const std::vector<RawElement>* extra_elements = nullptr;
};

/// Writes `mesh` as binary little endian PLY: float coordinates (double when
/// mesh.double_precision), uchar rgba colour when present, float quality, the mesh's vertex
/// attributes (raw, with their names and types), the extra ints; per face the corner list, uchar
/// filled, the face attributes. Throws IoError.
void write_ply(const std::string& path, const IndexedMesh& mesh, const WriteOptions& options = {});

/// What a streamed PLY will hold; counts must be known before the first vertex.
struct PlyLayout {
  uint64_t vertices = 0, faces = 0;
  bool double_precision = false, colors = false, quality = false, face_flags = false;
  PropertyBlock vertex_attributes, face_attributes;  // layouts only: each vertex()/face() passes its bytes
};

/// The binary writer for meshes that do not fit in memory, to a temporary file renamed by
/// commit() (destruction without commit removes it). The counts are the layout's, so each section
/// has its place from the start: vertices and faces may come interleaved, each element in order
/// (vertex(), face()), and vertex records may also be written as blocks in any order and from
/// several threads (encode_vertex, write_vertices; not mixed with vertex()).
class PlyStreamWriter {
 public:
  PlyStreamWriter(const std::string& path, const PlyLayout& layout, const WriteOptions& options = {});
  ~PlyStreamWriter();
  void vertex(const double p[3], const uint8_t* rgba, float quality, const uint8_t* attributes = nullptr);
  void face(const uint32_t v[3], uint8_t flags, const uint8_t* attributes = nullptr);
  std::size_t vertex_bytes() const;  // of one vertex record
  std::size_t face_bytes() const;
  /// One vertex's record into `out` (vertex_bytes()); thread-safe.
  void encode_vertex(char* out, const double p[3], const uint8_t* rgba, float quality,
                     const uint8_t* attributes = nullptr) const;
  /// `n` records from encode_vertex as vertices first .. first + n - 1; thread-safe.
  void write_vertices(uint64_t first, const char* records, std::size_t n);
  /// Throws std::logic_error when the counts differ from the layout's, IoError on a write error.
  void commit();

 private:
  void flush_vertices();
  void flush_faces();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PlyLayout layout_;
  std::string path_;
  const std::vector<RawElement>* extra_elements_ = nullptr;
  uint64_t vertices_ = 0, faces_ = 0;
};

/// Writes ascii PLY (for tests and small exchange files). Same atomic rename.
void write_ply_ascii(const std::string& path, const IndexedMesh& mesh, const WriteOptions& options = {});

}  // namespace gravifix
