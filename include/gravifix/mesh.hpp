#pragma once
/// \file gravifix/mesh.hpp
/// The triangle mesh every public gravifix call takes and returns: flat arrays, one entry per
/// vertex or face, in the units of the scan (gravifix never rescales coordinates).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gravifix::api {

/// The scalar types of a PLY property.
enum class ScalarType : uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// Bytes of one value of `t`.
std::size_t scalar_size(ScalarType t);

struct Property {
  std::string name;
  ScalarType type = ScalarType::float32;
  uint32_t offset = 0;  // within one item's record
};

/// Scalar properties of every vertex (or every face) beyond what the Mesh has fields for —
/// normals `nx ny nz`, `confidence`, `texture_u texture_v`, flags, any custom field — as one
/// fixed-size record of raw little-endian bytes per item, the properties in order. gravifix
/// never converts them: a level vertex carries its input vertex's record bit for bit
/// (docs/attributes.md).
struct PropertyBlock {
  std::vector<Property> properties;
  uint32_t stride = 0;         // bytes per item: the sum of the properties' sizes
  std::vector<uint8_t> bytes;  // stride per item, or empty when there are no properties

  bool empty() const { return properties.empty(); }
  std::size_t items() const { return stride ? bytes.size() / stride : 0; }
  /// Appends a property after the others (stride and offset follow); bytes are not touched.
  void add(std::string name, ScalarType type);
  /// Index of the property `name`, or -1.
  int find(std::string_view name) const;
  /// Item i's value of property p as a double (any type) / set from a double (converted
  /// as C++ converts it, static_cast: an integer type truncates).
  double get(std::size_t i, int p) const;
  void set(std::size_t i, int p, double value);
};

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
  /// One per vertex, or empty: the PLY's `quality` (written as float).
  std::vector<float> quality;
  /// The other scalar vertex properties (one record per vertex), or empty. Not named x, y, z,
  /// red, green, blue, alpha or quality (those have their own fields). A level read back has
  /// its `orig_index` here.
  PropertyBlock vertex_properties;
  /// The scalar face properties beyond the corners and `filled` (one record per face), or empty.
  PropertyBlock face_properties;
  /// Write the coordinates as double (the input had double or 32-bit integer coordinates, which a
  /// float cannot hold exactly); false writes float.
  bool double_precision = false;

  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t face_count() const { return triangles.size() / 3; }
};

}  // namespace gravifix::api
