#pragma once
// The scalar properties a vertex or face carries beyond what the modules compute with (x y z,
// colour, quality; the face's corners): the file's bytes, kept as they are and never converted,
// so a level vertex, which is an input vertex, carries the scanner's values bit for bit.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "scalar_type.hpp"

namespace gravifix {

struct BlockProperty {
  std::string name;
  PlyScalar type = PlyScalar::float32;
  uint32_t offset = 0;  // within one item's bytes
};

/// One fixed-size record of raw scalar bytes per item (vertex or face), little endian, the
/// properties in the file's order.
struct PropertyBlock {
  std::vector<BlockProperty> properties;
  uint32_t stride = 0;         // bytes per item: the sum of the properties' sizes
  std::vector<uint8_t> bytes;  // stride per item, or empty

  bool empty() const { return properties.empty(); }
  std::size_t items() const { return stride ? bytes.size() / stride : 0; }
  const uint8_t* of(std::size_t i) const { return bytes.data() + i * stride; }
  uint8_t* of(std::size_t i) { return bytes.data() + i * stride; }
  int find(std::string_view name) const;
  /// Appends a property to the layout (before any bytes are held).
  void add(std::string name, PlyScalar type);
  /// The same properties without the bytes.
  PropertyBlock layout() const;
  bool same_layout(const PropertyBlock& o) const;
  /// Appends item i of `from` (same layout) to this block's bytes.
  void append_from(const PropertyBlock& from, std::size_t i) { bytes.insert(bytes.end(), from.of(i), from.of(i) + stride); }
};

/// The block without the property `name` (the same block when it has none).
PropertyBlock without_property(const PropertyBlock& block, std::string_view name);

/// The value of an item made between `n` others (a vertex inside a filled hole: its loop's
/// vertices), written to `out` (stride bytes): floating-point properties the mean of the n values
/// (nx ny nz then scaled to unit length, though clean recomputes them from the surface afterwards);
/// integer properties (flags, ids, counts, uchar fields) 0, a value no mean would make meaningful.
void blend_items(const PropertyBlock& layout, const uint8_t* const* from, std::size_t n, uint8_t* out);

/// The clean mesh's record of where each vertex came from, written when the input has attributes
/// of its own: `int input_index` (the input vertex's index, -1 for a vertex cleaning made) and
/// `uchar created` (1 for such a vertex). provenance_layout appends them to a layout (a layout
/// that has both already, a clean mesh cleaned again, keeps them in place); set_provenance fills
/// them in one item (`input_index`: UINT32_MAX for a made vertex).
PropertyBlock provenance_layout(const PropertyBlock& layout);
class Provenance {
 public:
  explicit Provenance(const PropertyBlock& layout);  // a provenance_layout
  void set(uint8_t* item, uint32_t input_index) const;

 private:
  const PropertyBlock& layout_;
  int index_, created_;
};
/// The whole block with provenance: `original`, per item, its input index or UINT32_MAX.
void add_provenance(PropertyBlock& block, const std::vector<uint32_t>& original);

/// Property indices of nx, ny, nz (all three floating point), or -1s.
struct NormalFields {
  int axis[3] = {-1, -1, -1};
  bool present() const { return axis[0] >= 0; }
};
NormalFields normal_fields(const PropertyBlock& layout);

/// Reads / writes property p of one item as a double (floating or integer types).
double get_value(const PropertyBlock& layout, const uint8_t* item, int p);
void set_value(const PropertyBlock& layout, uint8_t* item, int p, double value);

}  // namespace gravifix
