#pragma once
// Helpers shared by the stream/diagnose tests: temporary folders, whole-file byte I/O, and a small
// PLY generator that writes any element/property layout in ascii or either binary byte order.
// The generator is deliberately independent of src/stream (its own type table, its own byte
// swapping), so a reader bug cannot hide behind the same bug in the code that made the file.
#include <stdlib.h>  // mkdtemp
#include <time.h>    // clock_gettime

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace gftest {

/// CPU seconds used by this process so far, every thread summed. Time bounds in tests are on CPU
/// time, not wall time: a machine loaded by other jobs stretches the wall clock of an honest run,
/// but not the work it does (wall-clock figures belong in bench/).
inline double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// Equal bit patterns (so -0.0 differs from 0.0, and a NaN equals the same NaN).
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

namespace fs = std::filesystem;

inline std::string data_file(const std::string& name) { return std::string(GRAVIFIX_TEST_DATA) + "/" + name; }
inline std::string shared_file(const std::string& rel) { return std::string(GRAVIFIX_SHARED_DATA) + "/" + rel; }

/// A fresh folder under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "gravifix-test-XXXXXX").string();
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (mkdtemp(buf.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = buf.data();
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  /// Names of the entries directly in the folder, sorted.
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  fs::path path_;
};

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot create " + path);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// ---- PLY generator ------------------------------------------------------------------------------

enum class Enc { ascii, binary_le, binary_be };

inline const char* format_name(Enc e) {
  switch (e) {
    case Enc::ascii: return "ascii";
    case Enc::binary_le: return "binary_little_endian";
    case Enc::binary_be: return "binary_big_endian";
  }
  return "?";
}

enum class Kind { sint, uint, real };
struct TypeInfo {
  std::size_t size;
  Kind kind;
};

/// The PLY scalar names, classic and sized (Turk 1994; rply aliases).
inline TypeInfo type_info(const std::string& name) {
  if (name == "char" || name == "int8") return {1, Kind::sint};
  if (name == "uchar" || name == "uint8") return {1, Kind::uint};
  if (name == "short" || name == "int16") return {2, Kind::sint};
  if (name == "ushort" || name == "uint16") return {2, Kind::uint};
  if (name == "int" || name == "int32") return {4, Kind::sint};
  if (name == "uint" || name == "uint32") return {4, Kind::uint};
  if (name == "float" || name == "float32") return {4, Kind::real};
  if (name == "double" || name == "float64") return {8, Kind::real};
  throw std::logic_error("test generator: unknown type " + name);
}

/// Appends `size` bytes of the little-endian value `raw` in the requested byte order.
inline void put_raw(std::string& out, uint64_t raw, std::size_t size, bool big_endian) {
  for (std::size_t i = 0; i < size; ++i) {
    std::size_t shift = 8 * (big_endian ? size - 1 - i : i);
    out.push_back(static_cast<char>((raw >> shift) & 0xFF));
  }
}

/// Appends one value of PLY type `type` in binary.
inline void put_binary(std::string& out, const std::string& type, double value, bool big_endian) {
  TypeInfo t = type_info(type);
  uint64_t raw = 0;
  if (t.kind == Kind::real && t.size == 4) {
    float f = static_cast<float>(value);
    uint32_t u;
    std::memcpy(&u, &f, 4);
    raw = u;
  } else if (t.kind == Kind::real) {
    std::memcpy(&raw, &value, 8);
  } else if (t.kind == Kind::sint) {
    raw = static_cast<uint64_t>(static_cast<int64_t>(value));
  } else {
    raw = static_cast<uint64_t>(value);
  }
  put_raw(out, raw, t.size, big_endian);
}

/// One ascii token for a value of PLY type `type` (float32 with 9 significant digits, so it reads
/// back to the same float; float64 with 17).
inline std::string ascii_token(const std::string& type, double value) {
  TypeInfo t = type_info(type);
  char buf[64];
  if (t.kind == Kind::real) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    if (t.size == 4)
      std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(static_cast<float>(value)));
    else
      std::snprintf(buf, sizeof buf, "%.17g", value);
  } else if (t.kind == Kind::sint) {
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(value));
  } else {
    std::snprintf(buf, sizeof buf, "%llu", static_cast<unsigned long long>(value));
  }
  return buf;
}

struct GenProp {
  std::string name;
  std::string type;            // value type (item type of a list)
  std::string count_type;      // non-empty: a list property with this length type
  bool is_list() const { return !count_type.empty(); }
};

struct GenElement {
  std::string name;
  std::vector<GenProp> props;
  /// records[r][p] holds the values of property p of record r: one value for a scalar, the list
  /// items for a list.
  std::vector<std::vector<std::vector<double>>> records;
  /// When set, written as the declared count instead of records.size() (for lying headers).
  int64_t declared_count = -1;
};

struct GenStyle {
  Enc enc = Enc::ascii;
  bool crlf = false;                       // CRLF line ends in the header (and the ascii body)
  std::string count_pad = " ";             // between "element <name>" and the count
  std::string separator = " ";             // between ascii tokens
  bool trailing_space = false;             // ascii records end with a space, as zipper writes them
  std::vector<std::string> header_lines;   // extra lines right after "format" (comment, obj_info)
  /// Extra lines inserted right after the first property of the element with that index.
  std::vector<std::pair<std::size_t, std::string>> inner_lines;
};

inline std::string make_ply(const std::vector<GenElement>& elements, const GenStyle& style = {}) {
  const std::string eol = style.crlf ? "\r\n" : "\n";
  std::string out = "ply" + eol + "format " + format_name(style.enc) + " 1.0" + eol;
  for (const auto& l : style.header_lines) out += l + eol;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    const GenElement& el = elements[e];
    int64_t count = el.declared_count >= 0 ? el.declared_count : static_cast<int64_t>(el.records.size());
    out += "element " + el.name + style.count_pad + std::to_string(count) + eol;
    for (std::size_t p = 0; p < el.props.size(); ++p) {
      const GenProp& pr = el.props[p];
      if (pr.is_list())
        out += "property list " + pr.count_type + " " + pr.type + " " + pr.name + eol;
      else
        out += "property " + pr.type + " " + pr.name + eol;
      if (p == 0)
        for (const auto& [idx, line] : style.inner_lines)
          if (idx == e) out += line + eol;
    }
  }
  out += "end_header" + eol;
  const bool big = style.enc == Enc::binary_be;
  for (const GenElement& el : elements) {
    for (const auto& rec : el.records) {
      if (style.enc == Enc::ascii) {
        std::string line;
        auto add = [&](const std::string& tok) {
          if (!line.empty()) line += style.separator;
          line += tok;
        };
        for (std::size_t p = 0; p < el.props.size(); ++p) {
          const GenProp& pr = el.props[p];
          if (pr.is_list()) add(ascii_token(pr.count_type, static_cast<double>(rec[p].size())));
          for (double v : rec[p]) add(ascii_token(pr.type, v));
        }
        if (style.trailing_space) line += " ";
        out += line + eol;
      } else {
        for (std::size_t p = 0; p < el.props.size(); ++p) {
          const GenProp& pr = el.props[p];
          if (pr.is_list()) put_binary(out, pr.count_type, static_cast<double>(rec[p].size()), big);
          for (double v : rec[p]) put_binary(out, pr.type, v, big);
        }
      }
    }
  }
  return out;
}

/// A vertex element with float x y z and a face element with list uchar int vertex_indices.
inline std::vector<GenElement> simple_mesh_elements(const std::vector<double>& xyz,
                                                    const std::vector<std::vector<double>>& faces,
                                                    const std::string& coord = "float",
                                                    const std::string& count_type = "uchar",
                                                    const std::string& index_type = "int") {
  GenElement v{"vertex", {{"x", coord, ""}, {"y", coord, ""}, {"z", coord, ""}}, {}};
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) v.records.push_back({{xyz[i]}, {xyz[i + 1]}, {xyz[i + 2]}});
  GenElement f{"face", {{"vertex_indices", index_type, count_type}}, {}};
  for (const auto& face : faces) f.records.push_back({face});
  return {v, f};
}

// ---- The reference "cube with a hole" -----------------------------------------------------------
//
//        7-------6        Box [-1.5, 2.25] x [0.125, 3] x [-0.75, 10.5]: every coordinate and
//       /|      /|        every face area is exact in float, so all encodings must agree bit for
//      4-------5 |        bit. The top (z = 10.5: 4 5 6 7) is missing: 10 triangles, one hole
//      | 3-----|-2        bounded by the 4 edges 4-5 5-6 6-7 7-4.
//      |/      |/         Edges: 12 cube edges + 5 face diagonals = 17; V - E + F = 8 - 17 + 10 = 1.
//      0-------1          Area: dx*dy + 2*dx*dz + 2*dy*dz = 10.78125 + 84.375 + 64.6875 = 159.84375.
struct RefCube {
  std::vector<double> positions;
  std::vector<uint8_t> rgba;
  std::vector<double> normals;
  std::vector<uint32_t> triangles;
};

inline RefCube ref_cube() {
  RefCube c;
  const double X[2] = {-1.5, 2.25}, Y[2] = {0.125, 3.0}, Z[2] = {-0.75, 10.5};
  const int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const double s = 0.57735026918962576;  // 1/sqrt(3): corner normals point away from the centre
  for (const auto& k : corner) {
    c.positions.insert(c.positions.end(), {X[k[0]], Y[k[1]], Z[k[2]]});
    c.normals.insert(c.normals.end(), {k[0] ? s : -s, k[1] ? s : -s, k[2] ? s : -s});
  }
  // Channel values include 0, 1, 254, 255 and the awkward thirds 127/128 for the float scaling.
  c.rgba = {255, 0,   0,   255, 0,   255, 0,   128, 0,   0, 255, 0,   255, 255, 255, 1,
            0,   0,   0,   254, 128, 64,  32,  200, 1,   2, 3,   100, 254, 127, 51,  77};
  c.triangles = {0, 2, 1, 0, 3, 2,   // bottom z = -0.75
                 0, 1, 5, 0, 5, 4,   // front y = 0.125
                 3, 7, 6, 3, 6, 2,   // back y = 3
                 0, 4, 7, 0, 7, 3,   // left x = -1.5
                 1, 2, 6, 1, 6, 5};  // right x = 2.25
  return c;
}

}  // namespace gftest
