#include "ply_header.hpp"

#include <charconv>

#include "core/errors.hpp"

namespace gravifix {

std::string_view to_string(PlyFormat f) {
  switch (f) {
    case PlyFormat::ascii: return "ascii";
    case PlyFormat::binary_little_endian: return "binary_little_endian";
    case PlyFormat::binary_big_endian: return "binary_big_endian";
  }
  return "?";
}

std::string_view to_string(PlyScalar t) {
  switch (t) {
    case PlyScalar::int8: return "char";
    case PlyScalar::uint8: return "uchar";
    case PlyScalar::int16: return "short";
    case PlyScalar::uint16: return "ushort";
    case PlyScalar::int32: return "int";
    case PlyScalar::uint32: return "uint";
    case PlyScalar::float32: return "float";
    case PlyScalar::float64: return "double";
  }
  return "?";
}

std::optional<PlyScalar> parse_scalar(std::string_view n) {
  if (n == "char" || n == "int8") return PlyScalar::int8;
  if (n == "uchar" || n == "uint8") return PlyScalar::uint8;
  if (n == "short" || n == "int16") return PlyScalar::int16;
  if (n == "ushort" || n == "uint16") return PlyScalar::uint16;
  if (n == "int" || n == "int32") return PlyScalar::int32;
  if (n == "uint" || n == "uint32") return PlyScalar::uint32;
  if (n == "float" || n == "float32") return PlyScalar::float32;
  if (n == "double" || n == "float64") return PlyScalar::float64;
  return std::nullopt;
}

std::size_t PlyElement::fixed_record_size() const {
  std::size_t s = 0;
  for (const auto& p : properties) {
    if (p.is_list) return 0;
    s += scalar_size(p.type);
  }
  return s;
}

int PlyElement::find(std::string_view property) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == property) return static_cast<int>(i);
  return -1;
}

const PlyElement* PlyHeader::element(std::string_view name) const {
  int i = element_index(name);
  return i < 0 ? nullptr : &elements[i];
}

int PlyHeader::element_index(std::string_view name) const {
  for (std::size_t i = 0; i < elements.size(); ++i)
    if (elements[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {

// Splits a header line on spaces and tabs; empty tokens are skipped so padded counts
// ("element vertex       6789") parse.
std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// A header longer than this is not a PLY header but a binary file that happens to start with "ply".
constexpr std::size_t kMaxHeaderBytes = 16u << 20;

}  // namespace

PlyHeader parse_ply_header(const char* data, std::size_t size, const std::string& file) {
  PlyHeader h;
  std::size_t pos = 0;
  std::size_t line_no = 0;
  bool saw_format = false;
  bool saw_end = false;
  auto where = [&] { return "header line " + std::to_string(line_no); };
  const std::size_t limit = std::min(size, kMaxHeaderBytes);

  while (pos < limit) {
    std::size_t eol = pos;
    while (eol < limit && data[eol] != '\n') ++eol;
    if (eol >= limit) break;  // no complete line left: truncated header
    std::string_view line(data + pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = eol + 1;
    ++line_no;

    if (line_no == 1) {
      if (line != "ply")
        throw PlyError(file, where(), "not a PLY file: the first line must be \"ply\"");
      continue;
    }
    auto w = split_words(line);
    if (w.empty()) continue;
    const std::string_view key = w[0];
    if (key == "format") {
      if (w.size() < 3) throw PlyError(file, where(), "expected \"format <encoding> 1.0\"");
      if (w[1] == "ascii") h.format = PlyFormat::ascii;
      else if (w[1] == "binary_little_endian") h.format = PlyFormat::binary_little_endian;
      else if (w[1] == "binary_big_endian") h.format = PlyFormat::binary_big_endian;
      else
        throw PlyError(file, where(),
                       "unknown format \"" + std::string(w[1]) +
                           "\" (expected ascii, binary_little_endian or binary_big_endian)");
      if (w[2] != "1.0" && w[2] != "1")
        throw PlyError(file, where(), "unsupported PLY version \"" + std::string(w[2]) + "\"");
      saw_format = true;
    } else if (key == "comment" || key == "obj_info") {
      std::size_t k = line.find(key) + key.size();
      while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
      h.comments.emplace_back(line.substr(k));
    } else if (key == "element") {
      if (w.size() != 3) throw PlyError(file, where(), "expected \"element <name> <count>\"");
      PlyElement e;
      e.name = std::string(w[1]);
      auto [p, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || p != w[2].data() + w[2].size())
        throw PlyError(file, where(),
                       "element count \"" + std::string(w[2]) + "\" is not a non-negative integer");
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) throw PlyError(file, where(), "property declared before any element");
      PlyProperty p;
      if (w.size() >= 2 && w[1] == "list") {
        if (w.size() != 5)
          throw PlyError(file, where(), "expected \"property list <count type> <item type> <name>\"");
        auto ct = parse_scalar(w[2]);
        auto it = parse_scalar(w[3]);
        if (!ct) throw PlyError(file, where(), "unknown scalar type \"" + std::string(w[2]) + "\"");
        if (!it) throw PlyError(file, where(), "unknown scalar type \"" + std::string(w[3]) + "\"");
        if (*ct == PlyScalar::float32 || *ct == PlyScalar::float64)
          throw PlyError(file, where(), "a list count type must be an integer type");
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
        p.name = std::string(w[4]);
      } else {
        if (w.size() != 3) throw PlyError(file, where(), "expected \"property <type> <name>\"");
        auto t = parse_scalar(w[1]);
        if (!t) throw PlyError(file, where(), "unknown scalar type \"" + std::string(w[1]) + "\"");
        p.type = *t;
        p.name = std::string(w[2]);
      }
      h.elements.back().properties.push_back(std::move(p));
    } else if (key == "end_header") {
      saw_end = true;
      break;
    } else {
      throw PlyError(file, where(), "unknown header keyword \"" + std::string(key) + "\"");
    }
  }
  if (line_no == 0) {
    if (size >= 3 && std::string_view(data, 3) == "ply")
      throw PlyError(file, "header line 1", "truncated header: no \"end_header\" line");
    throw PlyError(file, "header line 1", size == 0 ? "empty file: not a PLY file"
                                                     : "not a PLY file: the first line must be \"ply\"");
  }
  if (!saw_end)
    throw PlyError(file, where(), "truncated header: no \"end_header\" line");
  if (!saw_format) throw PlyError(file, where(), "the header has no \"format\" line");
  h.body_offset = pos;
  h.header_lines = line_no;
  return h;
}

}  // namespace gravifix
