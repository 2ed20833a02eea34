#pragma once
// Decoding of PLY scalars and the layout of the vertex element, shared by the reader (whole mesh)
// and the mapped view (random access for the out-of-core pipeline).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "core/errors.hpp"
#include "ply_header.hpp"
#include "core/property_block.hpp"

namespace gravifix::ply_layout {

// ---------------------------------------------------------------------------------------------
// Scalar decoding. Binary records are unaligned, so every load goes through memcpy (which the
// compiler turns into a plain mov).

template <class T>
T load(const char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if (swap) {
    if constexpr (sizeof(T) == 2) {
      auto u = std::bit_cast<uint16_t>(v);
      v = std::bit_cast<T>(static_cast<uint16_t>(__builtin_bswap16(u)));
    } else if constexpr (sizeof(T) == 4) {
      v = std::bit_cast<T>(__builtin_bswap32(std::bit_cast<uint32_t>(v)));
    } else if constexpr (sizeof(T) == 8) {
      v = std::bit_cast<T>(__builtin_bswap64(std::bit_cast<uint64_t>(v)));
    }
  }
  return v;
}

// One value of type `t` as R (floating types truncate when R is an integer: only list counts and
// indices are read as integers, and the header check restricts those to integer types).
template <class R>
R load_as(const char* p, PlyScalar t, bool swap) {
  switch (t) {
    case PlyScalar::int8: return static_cast<R>(load<int8_t>(p, false));
    case PlyScalar::uint8: return static_cast<R>(load<uint8_t>(p, false));
    case PlyScalar::int16: return static_cast<R>(load<int16_t>(p, swap));
    case PlyScalar::uint16: return static_cast<R>(load<uint16_t>(p, swap));
    case PlyScalar::int32: return static_cast<R>(load<int32_t>(p, swap));
    case PlyScalar::uint32: return static_cast<R>(load<uint32_t>(p, swap));
    case PlyScalar::float32: return static_cast<R>(load<float>(p, swap));
    case PlyScalar::float64: return static_cast<R>(load<double>(p, swap));
  }
  return 0;
}

inline double load_real(const char* p, PlyScalar t, bool swap) { return load_as<double>(p, t, swap); }
inline int64_t load_int(const char* p, PlyScalar t, bool swap) { return load_as<int64_t>(p, t, swap); }

inline bool is_float(PlyScalar t) { return t == PlyScalar::float32 || t == PlyScalar::float64; }

inline uint8_t to_color_byte(double v, PlyScalar t) {
  if (is_float(t)) {
    if (!(v > 0)) return 0;  // also NaN
    if (v >= 1) return 255;
    return static_cast<uint8_t>(std::lround(v * 255.0));
  }
  if (t == PlyScalar::uint16) return static_cast<uint8_t>(std::lround(v / 257.0));
  return static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
}


// ---------------------------------------------------------------------------------------------
// Layout of the vertex element: which properties the mesh keeps, at which offsets.

struct Field {
  int property = -1;  // index in the element, -1 when absent
  PlyScalar type = PlyScalar::float32;
  std::size_t offset = 0;  // within a fixed-size record
};

struct VertexLayout {
  Field xyz[3];
  Field rgba[4];
  Field quality;
  std::vector<Field> kept;  // every other scalar property, in the file's order: kept raw
  bool has_normals = false;
  /// Whether the coordinates must be written back as double: a float holds every value of the 8-
  /// and 16-bit integer types exactly, but not every double, int32 or uint32 value (16777217 does
  /// not survive), and a written coordinate that moved is a result nobody checked.
  bool double_coordinates() const {
    for (const Field& f : xyz)
      if (f.type == PlyScalar::float64 || f.type == PlyScalar::int32 || f.type == PlyScalar::uint32) return true;
    return false;
  }
};

inline Field field_of(const PlyElement& e, std::initializer_list<std::string_view> names) {
  Field f;
  for (auto n : names) {
    int i = e.find(n);
    if (i < 0) continue;
    f.property = i;
    f.type = e.properties[i].type;
    std::size_t off = 0;
    for (int k = 0; k < i; ++k) off += scalar_size(e.properties[k].type);
    f.offset = off;  // meaningful only when no list precedes it; checked by the caller
    return f;
  }
  return f;
}

/// Every scalar property of e whose index is not in `used`, in order (offsets as field_of's).
inline std::vector<Field> kept_fields(const PlyElement& e, const std::vector<int>& used) {
  std::vector<Field> out;
  std::size_t off = 0;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const PlyProperty& p = e.properties[i];
    const bool taken = std::find(used.begin(), used.end(), static_cast<int>(i)) != used.end();
    if (!p.is_list && !taken) out.push_back(Field{static_cast<int>(i), p.type, off});
    off += scalar_size(p.is_list ? p.count_type : p.type);
  }
  return out;
}

inline VertexLayout vertex_layout(const PlyElement& e, const std::string& file) {
  VertexLayout L;
  L.xyz[0] = field_of(e, {"x"});
  L.xyz[1] = field_of(e, {"y"});
  L.xyz[2] = field_of(e, {"z"});
  for (const Field& f : L.xyz) {
    if (f.property < 0)
      throw PlyError(file, "header", "element vertex has no x, y and z properties");
    if (e.properties[f.property].is_list)
      throw PlyError(file, "header", "vertex coordinates must be scalar properties, not lists");
  }
  L.rgba[0] = field_of(e, {"red", "diffuse_red", "r"});
  L.rgba[1] = field_of(e, {"green", "diffuse_green", "g"});
  L.rgba[2] = field_of(e, {"blue", "diffuse_blue", "b"});
  L.rgba[3] = field_of(e, {"alpha", "diffuse_alpha", "a"});
  if (L.rgba[0].property < 0 || L.rgba[1].property < 0 || L.rgba[2].property < 0)
    L.rgba[0].property = L.rgba[1].property = L.rgba[2].property = L.rgba[3].property = -1;
  for (Field& f : L.rgba)
    if (f.property >= 0 && e.properties[f.property].is_list) f.property = -1;
  L.quality = field_of(e, {"quality", "scalar_quality"});
  if (L.quality.property >= 0 && e.properties[L.quality.property].is_list) L.quality.property = -1;
  L.has_normals = e.find("nx") >= 0 && e.find("ny") >= 0 && e.find("nz") >= 0;
  std::vector<int> used = {L.xyz[0].property, L.xyz[1].property, L.xyz[2].property, L.quality.property};
  for (const Field& f : L.rgba) used.push_back(f.property);
  L.kept = kept_fields(e, used);
  return L;
}

/// The block layout of `fields` (names and types of element e's properties).
inline PropertyBlock block_layout(const PlyElement& e, const std::vector<Field>& fields) {
  PropertyBlock b;
  for (const Field& f : fields) b.add(e.properties[f.property].name, f.type);
  return b;
}

/// Copies `fields` of one record (at `rec`; `offs`: each property's offset from rec, or null for
/// fixed records) into `out` in the block's layout, little endian: bytes are only reordered when
/// the file is big endian, never converted.
inline void copy_fields(const char* rec, const std::size_t* offs, const std::vector<Field>& fields, bool swap,
                        uint8_t* out) {
  for (const Field& f : fields) {
    const char* from = rec + (offs ? offs[f.property] : f.offset);
    const std::size_t n = scalar_size(f.type);
    if (swap)
      for (std::size_t k = 0; k < n; ++k) out[k] = static_cast<uint8_t>(from[n - 1 - k]);
    else
      std::memcpy(out, from, n);
    out += n;
  }
}

inline int face_list_property(const PlyElement& e) {
  int i = e.find("vertex_indices");
  if (i < 0) i = e.find("vertex_index");
  return i;
}

}  // namespace gravifix::ply_layout
