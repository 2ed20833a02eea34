// Wavefront OBJ into a binary PLY spill: positions, the colour extension, faces, normals, texture
// coordinates split at seams (mesh_formats.hpp).
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <unordered_map>

#include "mapped_file.hpp"
#include "mesh_formats.hpp"
#include "spill_writer.hpp"

namespace gravifix::detail {

namespace {

using spill::BufferedFile;

constexpr uint32_t kNone = UINT32_MAX;  // no texture coordinate / an invalid vertex index
// No scan has faces near this; the cap keeps a garbage line from holding gigabytes of corners.
constexpr std::size_t kMaxCorners = std::size_t(1) << 20;

// Vertex positions as floats (fits_float: the common case, half the memory) or doubles.
class Positions {
 public:
  void reserve(std::size_t vertices) {
    reserved_ = vertices;
    f_.reserve(3 * vertices);
  }
  /// From now on (before the first vertex), doubles.
  void use_double() {
    double_ = true;
    f_ = {};
    d_.reserve(3 * reserved_);
  }
  void add(const double p[3]) {
    if (!double_) f_.insert(f_.end(), {float(p[0]), float(p[1]), float(p[2])});
    else d_.insert(d_.end(), p, p + 3);
  }
  std::size_t size() const { return (double_ ? d_.size() : f_.size()) / 3; }
  bool is_double() const { return double_; }
  void get(std::size_t v, double p[3]) const {
    for (int a = 0; a < 3; ++a) p[a] = double_ ? d_[3 * v + a] : double(f_[3 * v + a]);
  }

 private:
  std::vector<float> f_;
  std::vector<double> d_;
  std::size_t reserved_ = 0;
  bool double_ = false;
};

// Thrown when a coordinate does not fit a float after vertices were kept as floats: the file is
// read again with doubles from its start, so every vertex gets its text's own double value.
struct ReadAgainAsDouble {};

struct ObjData {
  Positions xyz;
  // Per vertex when some vertex has colour (else empty): r g b a as bytes twice, read as 0..1
  // (times 255) and as 0..255, since which one the file uses is known only at its end (max_colour).
  std::vector<uint8_t> rgba;
  float max_colour = 0;
  uint64_t expected_vertices = 0;  // `v` lines, counted before parsing to size the arrays
  std::vector<float> uv;      // 2 per `vt`
  std::vector<float> vn;      // 3 per `vn`
  uint64_t face_records = 0;  // records in the side file
  bool alpha = false;
  bool any_vt_corner = false;
  bool any_vn_corner = false;
};

// A side file record: the corner count n, then n corners of these three indices (kNone: none).
constexpr std::size_t kCornerFields = 3;  // vertex, texture coordinate, normal

// 10^k for the exponents a double can hold, so the resolution of a token costs a lookup.
double power_of_ten(int k) {
  static const std::vector<double> table = [] {
    std::vector<double> t(700);
    for (int i = 0; i < 700; ++i) t[std::size_t(i)] = std::strtod(("1e" + std::to_string(i - 350)).c_str(), nullptr);  // 0 / inf past the range
    return t;
  }();
  return table[std::size_t(std::clamp(k, -350, 349) + 350)];
}

// Whether `d`, parsed from `tok`, is kept by a float as well as its text claims: at most 9
// significant digits (what a float needs), and the float nearest to d either lies within half a
// unit of the text's last digit (a float printed to that many digits: %.6f, %.9g) or prints back
// as d (the shortest round-trip form). Extra digits of a double (a georeferenced scan written
// with centimetres at 4e6) fail both, and the file keeps double coordinates.
bool fits_float(std::string_view tok, double d) {
  if (!std::isfinite(d)) return true;
  const std::size_t e = tok.find_first_of("eE");
  const std::string_view mant = tok.substr(0, e);
  const std::size_t dot = mant.find('.');
  int decimals = dot == std::string_view::npos ? 0 : int(mant.size() - dot - 1);
  int digits = 0;
  bool leading = true;
  for (char c : mant) {
    if (c < '0' || c > '9') continue;
    leading = leading && c == '0';
    digits += !leading;
  }
  if (digits > 9) return false;
  int exponent = 0;
  if (e != std::string_view::npos) {
    std::string_view x = tok.substr(e + 1);
    if (!x.empty() && x.front() == '+') x.remove_prefix(1);
    std::from_chars(x.data(), x.data() + x.size(), exponent);
  }
  const float f = static_cast<float>(d);
  if (std::abs(double(f) - d) <= 0.5 * power_of_ten(exponent - decimals)) return true;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, f);
  double back = 0;
  std::from_chars(buf, r.ptr, back);
  return back == d;
}

// One `v` line: x y z [w], or x y z r g b [a].
void read_vertex(std::string_view rest, ObjData& d, const std::function<void(const std::string&)>& fail) {
  double v[7];
  int n = 0;
  for (std::string_view tok = spill::next_token(rest); !tok.empty(); tok = spill::next_token(rest)) {
    if (n == 7) fail("a vertex with more than 7 values (x y z [w], or x y z r g b [a])");
    if (!spill::parse_number(tok, v[n])) fail("vertex value " + spill::quoted(tok) + " is not a number");
    if (n < 3 && !d.xyz.is_double() && !fits_float(tok, v[n])) {
      if (d.xyz.size() > 0) throw ReadAgainAsDouble{};
      d.xyz.use_double();
    }
    ++n;
  }
  if (n != 3 && n != 4 && n != 6 && n != 7)
    fail("a vertex with " + std::to_string(n) + " values (x y z [w], or x y z r g b [a])");
  const std::size_t index = d.xyz.size();
  d.xyz.add(v);
  if (n >= 6) {
    if (d.rgba.empty()) {
      d.rgba.reserve(8 * std::max<uint64_t>(d.expected_vertices, index + 1));
      d.rgba.assign(8 * index, 255);  // earlier vertices had none: white
    }
    uint8_t b[8];
    for (int k = 0; k < 4; ++k) {
      const double raw = k < 3 ? v[3 + k] : n == 7 ? v[6] : -1.0;  // no alpha: opaque
      const double c = std::isnan(raw) ? 0.0 : raw;
      b[k] = c < 0 ? 255 : static_cast<uint8_t>(std::lround(std::clamp(c * 255.0, 0.0, 255.0)));
      b[4 + k] = c < 0 ? 255 : static_cast<uint8_t>(std::lround(std::clamp(c, 0.0, 255.0)));
      d.max_colour = std::max(d.max_colour, float(c));
    }
    d.rgba.insert(d.rgba.end(), b, b + 8);
    d.alpha = d.alpha || n == 7;
  } else if (!d.rgba.empty()) {
    d.rgba.insert(d.rgba.end(), 8, 255);
  }
}

// An OBJ index (1-based, or negative: relative to the `count` defined so far) as 0-based, or kNone
// when it is 0 or before the first. A positive index is checked against the final count later,
// since some writers refer to vertices defined further down.
bool resolve_index(std::string_view tok, uint64_t count, uint32_t& out) {
  int64_t i = 0;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), i);
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) return false;
  const int64_t z = i > 0 ? i - 1 : int64_t(count) + i;
  out = i == 0 || z < 0 || z >= int64_t(kNone) ? kNone : static_cast<uint32_t>(z);
  return true;
}

// One `f` line into the side file: n, then n (vertex, texture coordinate, normal) triples.
void read_face(std::string_view rest, ObjData& d, BufferedFile& side, const ConvertOptions& opt,
               std::vector<uint32_t>& corners, const std::function<void(const std::string&)>& fail) {
  const uint64_t nv = d.xyz.size(), nvt = d.uv.size() / 2, nvn = d.vn.size() / 3;
  corners.clear();
  for (std::string_view tok = spill::next_token(rest); !tok.empty(); tok = spill::next_token(rest)) {
    const std::size_t s1 = tok.find('/');
    const std::string_view vs = tok.substr(0, s1);
    std::string_view ts, ns;
    if (s1 != std::string_view::npos) {
      const std::size_t s2 = tok.find('/', s1 + 1);
      ts = tok.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
      if (s2 != std::string_view::npos) ns = tok.substr(s2 + 1);
    }
    uint32_t v = kNone, t = kNone, n = kNone;
    if (!resolve_index(vs, nv, v)) fail("face corner " + spill::quoted(tok) + " is not v, v/vt, v//vn or v/vt/vn");
    if (!ts.empty() && !resolve_index(ts, nvt, t))
      fail("face corner " + spill::quoted(tok) + " has a texture index that is not a number");
    if (!ns.empty() && !resolve_index(ns, nvn, n))
      fail("face corner " + spill::quoted(tok) + " has a normal index that is not a number");
    if (opt.strict_indices && (v == kNone || v >= nv))
      fail("face corner " + spill::quoted(tok) + " refers to a vertex out of the " + std::to_string(nv) +
           " defined so far");
    if (corners.size() >= kCornerFields * kMaxCorners)
      fail("a face with more than " + std::to_string(kMaxCorners) + " corners");
    corners.insert(corners.end(), {v, t, n});
    d.any_vt_corner = d.any_vt_corner || !ts.empty();
    d.any_vn_corner = d.any_vn_corner || !ns.empty();
  }
  side.write_value(static_cast<uint32_t>(corners.size() / kCornerFields));
  side.write(corners.data(), corners.size() * sizeof(uint32_t));
  ++d.face_records;
}

// `v` and `vt` lines, counted at memory speed so the arrays are allocated once at their size
// (grown by doubling, they would hold up to twice that at the end).
std::pair<uint64_t, uint64_t> count_vertex_lines(const MappedFile& f) {
  uint64_t v = 0, vt = 0;
  const char* p = f.data();
  const char* end = p + f.size();
  spill::PageReleaser pages(p);
  while (p < end) {
    while (p < end && spill::is_space(*p)) ++p;
    if (end - p > 2 && p[0] == 'v') {
      v += spill::is_space(p[1]);
      vt += p[1] == 't' && spill::is_space(p[2]);
    }
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p)));
    p = nl ? nl + 1 : end;
    pages.read_up_to(p);
  }
  return {v, vt};
}

ObjData parse(const MappedFile& f, const std::string& path, BufferedFile& side, const ConvertOptions& opt,
              bool as_double, ConvertStats& stats) {
  ObjData d;
  const auto [nv, nvt] = count_vertex_lines(f);
  d.expected_vertices = nv;
  d.xyz.reserve(nv);
  if (as_double) d.xyz.use_double();
  d.uv.reserve(2 * nvt);
  spill::Lines lines(f.data(), f.data() + f.size());
  const std::function<void(const std::string&)> fail = [&](const std::string& what) {
    throw PlyError(path, spill::at_line(lines.number()), what);
  };
  std::vector<uint32_t> corners;
  std::string_view line;
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view key = spill::next_token(rest);
    if (key == "v") {
      read_vertex(rest, d, fail);
    } else if (key == "f") {
      read_face(rest, d, side, opt, corners, fail);
    } else if (key == "vt") {
      float uv[2] = {0, 0};
      const std::string_view u = spill::next_token(rest), v = spill::next_token(rest);
      if (!spill::parse_number(u, uv[0]) || (!v.empty() && !spill::parse_number(v, uv[1])))
        fail("texture coordinate " + spill::quoted(u) + " " + spill::quoted(v) + " is not a number");
      d.uv.insert(d.uv.end(), uv, uv + 2);
    } else if (key == "vn") {
      float n[3];
      for (float& c : n)
        if (const std::string_view tok = spill::next_token(rest); !spill::parse_number(tok, c))
          fail("normal value " + spill::quoted(tok) + " is not a number");
      d.vn.insert(d.vn.end(), n, n + 3);
    }
    // Anything else (vp, o, g, s, usemtl, mtllib, l, p, curves, comments) is not geometry we keep.
  }
  if (d.xyz.size() >= kNone) throw InputError(path + ": more than 4294967294 vertices");
  stats.input_vertices = d.xyz.size();
  stats.input_faces = d.face_records;
  return d;
}

// The texture coordinate of each vertex, and the copies a seam needs: a vertex whose corners
// refer to different values (not only different `vt` lines) keeps the first value, and each
// further value gets a copy of the vertex.
struct CornerKey {
  uint32_t v;
  uint64_t uv;  // uv_bits
  bool operator==(const CornerKey&) const = default;
};
struct CornerHash {
  std::size_t operator()(const CornerKey& k) const { return std::hash<uint64_t>()(k.uv * 0x9E3779B97F4A7C15ull ^ k.v); }
};

struct Seams {
  std::vector<uint32_t> vt_of;          // per vertex: its (first) texture coordinate, or kNone
  std::vector<uint32_t> copy_source;    // per copy: the vertex it copies
  std::vector<uint32_t> copy_vt;        // per copy: its texture coordinate
  std::unordered_map<CornerKey, uint32_t, CornerHash> copy_of;  // a seam corner's value -> its copy
  std::vector<uint8_t> seam;            // per vertex: has several values
};

uint64_t uv_bits(const std::vector<float>& uv, uint32_t t) {
  const float u = uv[2 * std::size_t(t)] == 0.0f ? 0.0f : uv[2 * std::size_t(t)];
  const float v = uv[2 * std::size_t(t) + 1] == 0.0f ? 0.0f : uv[2 * std::size_t(t) + 1];
  return uint64_t(std::bit_cast<uint32_t>(u)) << 32 | std::bit_cast<uint32_t>(v);
}

// Reads the side file's records one by one: fn(corners, n).
template <class Fn>
void for_each_record(const std::string& side_path, uint64_t records, Fn&& fn) {
  BufferedFile in(side_path, false);
  std::vector<uint32_t> c;
  for (uint64_t r = 0; r < records; ++r) {
    uint32_t n = 0;
    if (!in.read_value(n)) throw IoError(side_path + ": the side file of faces is shorter than written");
    c.resize(kCornerFields * std::size_t(n));
    if (n && !in.read(c.data(), c.size() * sizeof(uint32_t)))
      throw IoError(side_path + ": the side file of faces is shorter than written");
    fn(c.data(), n);
  }
}

uint32_t valid_vt(uint32_t t, std::size_t nvt) { return t < nvt ? t : kNone; }

Seams find_seams(const ObjData& d, const std::string& side_path) {
  const std::size_t nv = d.xyz.size(), nvt = d.uv.size() / 2;
  Seams s;
  s.vt_of.assign(nv, kNone);
  s.seam.assign(nv, 0);
  for_each_record(side_path, d.face_records, [&](const uint32_t* c, uint32_t n) {
    for (uint32_t k = 0; k < n; ++k) {
      const uint32_t v = c[kCornerFields * k], t = valid_vt(c[kCornerFields * k + 1], nvt);
      if (v >= nv || t == kNone) continue;
      if (s.vt_of[v] == kNone) s.vt_of[v] = t;
      else if (s.vt_of[v] != t && uv_bits(d.uv, s.vt_of[v]) != uv_bits(d.uv, t)) s.seam[v] = 1;
    }
  });
  for_each_record(side_path, d.face_records, [&](const uint32_t* c, uint32_t n) {
    for (uint32_t k = 0; k < n; ++k) {
      const uint32_t v = c[kCornerFields * k], t = valid_vt(c[kCornerFields * k + 1], nvt);
      if (v >= nv || t == kNone || !s.seam[v] || uv_bits(d.uv, t) == uv_bits(d.uv, s.vt_of[v])) continue;
      auto [it, inserted] = s.copy_of.try_emplace(CornerKey{v, uv_bits(d.uv, t)}, kNone);
      if (!inserted) continue;
      if (nv + s.copy_source.size() >= kNone - 1) throw InputError(side_path + ": too many seam copies");
      it->second = static_cast<uint32_t>(nv + s.copy_source.size());
      s.copy_source.push_back(v);
      s.copy_vt.push_back(t);
    }
  });
  return s;
}

// Each vertex's normal from the `vn` its corners name: that normal's floats as the file gives
// them when every corner names the same value (the usual per-vertex normal: a measurement, kept
// as it is); the unit-length mean of its corners' normals when they differ (a flat-shaded or
// creased file: counted in `blended`); 0 0 0 when no corner names one.
struct Normals {
  std::vector<float> n;  // 3 per vertex
  uint64_t blended = 0;
};

Normals vertex_normals(const ObjData& d, const std::string& side_path) {
  const std::size_t nv = d.xyz.size(), nvn = d.vn.size() / 3;
  Normals out;
  out.n.assign(3 * nv, 0.0f);
  std::vector<uint32_t> first(nv, kNone);
  std::vector<uint8_t> several(nv, 0);
  std::vector<double> sum;  // 3 per vertex, only once some vertex has several
  auto same = [&](uint32_t a, uint32_t b) { return std::memcmp(&d.vn[3 * std::size_t(a)], &d.vn[3 * std::size_t(b)], 12) == 0; };
  for_each_record(side_path, d.face_records, [&](const uint32_t* c, uint32_t n) {
    for (uint32_t k = 0; k < n; ++k) {
      const uint32_t v = c[kCornerFields * k], t = c[kCornerFields * k + 2];
      if (v >= nv || t >= nvn) continue;
      if (first[v] == kNone) first[v] = t;
      else if (!several[v] && first[v] != t && !same(first[v], t)) several[v] = 1;
    }
  });
  if (std::find(several.begin(), several.end(), 1) != several.end()) {
    sum.assign(3 * nv, 0.0);
    for_each_record(side_path, d.face_records, [&](const uint32_t* c, uint32_t n) {
      for (uint32_t k = 0; k < n; ++k) {
        const uint32_t v = c[kCornerFields * k], t = c[kCornerFields * k + 2];
        if (v >= nv || t >= nvn || !several[v]) continue;
        for (int a = 0; a < 3; ++a) sum[3 * std::size_t(v) + a] += d.vn[3 * std::size_t(t) + a];
      }
    });
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (first[v] == kNone) continue;
    float* to = &out.n[3 * v];
    if (!several[v]) {
      std::memcpy(to, &d.vn[3 * std::size_t(first[v])], 12);
      continue;
    }
    ++out.blended;
    const double* m = &sum[3 * v];
    const double len = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    for (int a = 0; a < 3; ++a) to[a] = len > 0 && std::isfinite(len) ? static_cast<float>(m[a] / len) : 0.0f;
  }
  return out;
}

uint32_t corner_vertex(const Seams& s, const ObjData& d, uint32_t v, uint32_t t) {
  const std::size_t nv = d.xyz.size();
  if (v >= nv) return kNone;
  t = valid_vt(t, d.uv.size() / 2);
  if (!s.seam.empty() && s.seam[v] && t != kNone && uv_bits(d.uv, t) != uv_bits(d.uv, s.vt_of[v])) {
    const auto it = s.copy_of.find(CornerKey{v, uv_bits(d.uv, t)});
    if (it != s.copy_of.end()) return it->second;
  }
  return v;
}

void write_spill(const ObjData& d, const Seams& s, const Normals& normals, const std::string& path,
                 const std::string& side_path, const std::string& ply_path, ConvertStats& stats) {
  const std::size_t nv = d.xyz.size();
  spill::VertexLayout layout;
  layout.count = nv + s.copy_source.size();
  layout.double_precision = d.xyz.is_double();
  layout.colors = !d.rgba.empty();
  layout.alpha = d.alpha;
  layout.texture = d.any_vt_corner && !d.uv.empty();
  layout.normals = !normals.n.empty();
  uint64_t faces = 0;
  for_each_record(side_path, d.face_records, [&](const uint32_t*, uint32_t n) {
    faces += n > 255 ? n - 2 : 1;
    stats.large_polygons += n > 255;
  });
  // 0..1 floats scale to 0..255; a file where some value exceeds 1 already uses 0..255. A vertex
  // without colour (in a file where others have it) is white; a missing alpha is opaque; NaN is 0.
  const std::size_t colour_half = d.max_colour > 1.0f ? 4 : 0;
  const spill::Remover partial{ply_path + ".tmp." + std::to_string(::getpid())};
  {
    BufferedFile out(partial.path, true);
    const std::string head = spill::header_text(
        layout, faces, "converted by gravifix from OBJ " + std::filesystem::path(path).filename().string());
    out.write(head.data(), head.size());
    auto vertex = [&](std::size_t v, uint32_t t) {
      const uint8_t* rgba = layout.colors ? &d.rgba[8 * v + colour_half] : nullptr;
      float uv[2] = {0, 0};
      if (layout.texture && t != kNone) uv[0] = d.uv[2 * std::size_t(t)], uv[1] = d.uv[2 * std::size_t(t) + 1];
      double p[3];
      d.xyz.get(v, p);
      spill::write_vertex(out, layout, p, rgba, uv, layout.normals ? &normals.n[3 * v] : nullptr);
    };
    for (std::size_t v = 0; v < nv; ++v) vertex(v, s.vt_of.empty() ? kNone : s.vt_of[v]);
    for (std::size_t c = 0; c < s.copy_source.size(); ++c) vertex(s.copy_source[c], s.copy_vt[c]);
    std::vector<int32_t> idx;
    for_each_record(side_path, d.face_records, [&](const uint32_t* c, uint32_t n) {
      idx.resize(n);
      for (uint32_t k = 0; k < n; ++k) {
        const uint32_t v = corner_vertex(s, d, c[kCornerFields * k], c[kCornerFields * k + 1]);
        idx[k] = v == kNone ? -1 : static_cast<int32_t>(v);
      }
      if (n <= 255) return spill::write_face(out, idx.data(), static_cast<uint8_t>(n));
      for (uint32_t k = 1; k + 1 < n; ++k) {  // the reader's fan, from the first corner
        const int32_t t[3] = {idx[0], idx[k], idx[k + 1]};
        spill::write_face(out, t, 3);
      }
    });
    out.close();
  }
  spill::commit(partial.path, ply_path);
  stats.vertices = layout.count;
  stats.faces = faces;
  stats.seam_copies = s.copy_source.size();
  stats.texture_coordinates = layout.texture;
  stats.normals = layout.normals;
  stats.normals_blended = normals.blended;
  stats.colors = layout.colors;
}

}  // namespace

ConvertStats convert_obj(const MappedFile& f, const std::string& path, const std::string& ply_path,
                         const ConvertOptions& opt) {
  ConvertStats stats;
  const spill::Remover side{ply_path + ".faces." + std::to_string(::getpid())};
  ObjData d;
  for (bool as_double : {false, true}) {
    try {
      BufferedFile out(side.path, true);
      d = parse(f, path, out, opt, as_double, stats);
      out.close();
      break;
    } catch (const ReadAgainAsDouble&) {
    }
  }
  f.check_unchanged();
  if (d.xyz.size() == 0) throw InputError(path + ": an OBJ with no vertices (no \"v\" line)");
  Seams s;
  if (d.any_vt_corner && !d.uv.empty()) s = find_seams(d, side.path);
  Normals normals;
  if (d.any_vn_corner && !d.vn.empty()) normals = vertex_normals(d, side.path);
  write_spill(d, s, normals, path, side.path, ply_path, stats);
  return stats;
}

}  // namespace gravifix::detail
