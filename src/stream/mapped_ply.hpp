#pragma once
// Random access to the vertices and streaming access to the faces of a PLY file that stays on
// disk: the out-of-core pipeline's input. Vertex records are read in place by stride (binary little
// or big endian); an ascii file is converted once to a binary spill that lives as long as the view.
// Memory cost: the pages being read, which release_pages() hands back.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "ply_header.hpp"
#include "core/property_block.hpp"
#include <vector>

namespace gravifix {

class MappedFile;

struct FaceStreamStats {
  uint64_t records = 0;
  uint64_t triangles = 0;
  uint64_t polygons_triangulated = 0;
  uint64_t faces_too_short = 0;   // fewer than 3 corners
  uint64_t invalid_faces = 0;     // an index negative or >= the vertex count
};

class MappedPly {
 public:
  /// Maps `path`. An ascii body is first spilled to binary in `temp_dir`. Throws PlyError naming
  /// the file and position, IoError, or InputError for a vertex element with list properties.
  /// `converted` (an STL or OBJ `path` only): the binary PLY an earlier read_ply converted it to
  /// (ReadOptions::keep_converted), mapped instead of converting again and left in place.
  MappedPly(const std::string& path, const std::string& temp_dir, const std::string& converted = {});
  ~MappedPly();
  MappedPly(const MappedPly&) = delete;
  MappedPly& operator=(const MappedPly&) = delete;

  const std::string& path() const { return path_; }
  const PlyHeader& header() const { return header_; }
  uint64_t vertex_count() const { return nv_; }
  uint64_t face_records() const { return nf_; }
  bool has_faces() const { return has_face_element_ && nf_ > 0; }
  bool has_colors() const { return color_; }
  bool has_quality() const { return quality_; }
  bool double_precision() const { return double_; }
  bool spilled() const { return !spill_.empty(); }
  uint64_t file_bytes() const;

  void position(uint64_t v, double p[3]) const;
  void color(uint64_t v, uint8_t rgba[4]) const;  // 255 alpha when the file has none
  float quality(uint64_t v) const;
  /// The layout of the vertex properties kept raw (IndexedMesh::attributes), without bytes.
  const PropertyBlock& attribute_layout() const { return attributes_; }
  /// Vertex v's kept properties, attribute_layout().stride bytes, little endian.
  void attributes(uint64_t v, uint8_t* out) const;
  /// The layout of the face properties kept raw (IndexedMesh::face_attributes: the scalars other
  /// than the corner list and `filled`), without bytes; empty when the faces have none.
  const PropertyBlock& face_attribute_layout() const { return face_attributes_; }
  /// Streams every triangle's face attributes (its record's, face_attribute_layout().stride bytes,
  /// little endian; each triangle of a fanned polygon gets its polygon's) in the order and
  /// numbering of for_each_triangle_block, `block` triangles at a time: fn(bytes, count).
  void for_each_face_attribute_block(const std::function<void(const uint8_t* bytes, std::size_t n)>& fn,
                                     std::size_t block = std::size_t(1) << 20) const;
  /// The elements other than vertex and face, as read_ply gives them (PlyData::extra_elements).
  std::vector<RawElement> extra_elements() const;

  /// Streams the faces in file order as triangles (polygons fan-triangulated), `block` records at
  /// a time: fn(first_triangle_index, tris, count). Faces with an out-of-range index or fewer than
  /// three corners are counted and skipped. Throws PlyError on a truncated or malformed body.
  FaceStreamStats for_each_triangle_block(
      const std::function<void(uint64_t first, const uint32_t* tris, std::size_t n)>& fn,
      std::size_t block = std::size_t(1) << 20) const;

  /// Throws InputChangedError when the file changed or a read of it failed since it was mapped
  /// (MappedFile::check_unchanged; for an ascii input, of its binary spill, which is what is read).
  void check_unchanged() const;

  /// Gives the mapped pages back (they stay in the page cache), so the resident set of a long
  /// run does not grow with the input.
  void release_pages() const;

 private:
  void release_range(std::size_t offset, std::size_t bytes) const;
  std::string path_, spill_;
  bool keep_spill_ = false;  // a `converted` file: not this view's to remove
  std::unique_ptr<MappedFile> file_;
  PlyHeader header_;
  uint64_t nv_ = 0, nf_ = 0;
  bool has_face_element_ = false, color_ = false, quality_ = false, double_ = false, swap_ = false;
  std::size_t vertex_begin_ = 0, vertex_stride_ = 0, face_begin_ = 0;
  int face_element_ = -1, face_list_ = -1;
  struct Field {
    int property = -1;
    PlyScalar type = PlyScalar::float32;
    std::size_t offset = 0;
  };
  Field xyz_[3], rgba_[4], q_;
  std::vector<Field> kept_;
  PropertyBlock attributes_;
  std::vector<Field> face_kept_;  // offsets unused: face records vary in length
  PropertyBlock face_attributes_;
  // x, y, z as three native-order floats (or doubles) side by side: positions are read with one
  // copy instead of a type switch per coordinate (they are read several times per face per pass).
  enum class Packed : uint8_t { no, float3, double3 } packed_ = Packed::no;
};

}  // namespace gravifix
