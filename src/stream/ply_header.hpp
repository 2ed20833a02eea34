#pragma once
// PLY header model and parser. The parser reads only the header text; bodies are read by
// ply_reader. Reference: Greg Turk's PLY format description (1994) and the rply conventions for
// type aliases (int8 ... float64).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/scalar_type.hpp"

namespace gravifix {

enum class PlyFormat { ascii, binary_little_endian, binary_big_endian };
std::string_view to_string(PlyFormat f);

std::string_view to_string(PlyScalar t);
/// Accepts both the classic names (char, uchar, ... double) and the sized ones (int8 ... float64).
std::optional<PlyScalar> parse_scalar(std::string_view name);

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyScalar type = PlyScalar::float32;        // value type (item type for lists)
  PlyScalar count_type = PlyScalar::uint8;    // list length type, meaningful when is_list
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  /// Byte size of one record when it has no list property, else 0.
  std::size_t fixed_record_size() const;
  /// Index of the property of that name, or -1.
  int find(std::string_view property) const;
};

/// An element other than vertex and face (camera, material, range grid): its header and its
/// records' bytes, little endian, copied through unchanged.
struct RawElement {
  PlyElement element;
  std::vector<char> bytes;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<std::string> comments;    // "comment" and "obj_info" lines, verbatim after the keyword
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;          // first byte after the "end_header" line
  std::size_t header_lines = 0;         // line number of "end_header" (1-based), for ascii positions

  const PlyElement* element(std::string_view name) const;
  int element_index(std::string_view name) const;
};

/// Parses the header at the start of `data` (size bytes). Throws PlyError naming `file` and the
/// header line on any problem: not a PLY, unknown format or type, truncated header, property
/// before any element, a count that is not a number. Accepts LF and CRLF line ends.
PlyHeader parse_ply_header(const char* data, std::size_t size, const std::string& file);

}  // namespace gravifix
