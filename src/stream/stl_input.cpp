// STL (binary and ascii) into a binary PLY spill: the soup welded as clean welds (mesh_formats.hpp).
#include <bit>
#include <cmath>
#include <algorithm>
#include <cstring>

#include <unistd.h>

#include "mapped_file.hpp"
#include "mesh_formats.hpp"
#include "spill_writer.hpp"

namespace gravifix::detail {

namespace {

using spill::BufferedFile;

constexpr std::size_t kBinaryHeader = 84, kBinaryFacet = 50;

// Identical finite coordinates (by value: -0.0 == +0.0) get one id, the first one's; NaN/Inf
// corners always get an id of their own, as clean's weld leaves them alone.
class Welder {
 public:
  Welder() : slots_(std::size_t(1) << 10, kEmpty), mask_(slots_.size() - 1) {}

  uint32_t add(const float p[3], const std::string& path) { return add(p, hash(p), path); }

  /// `h` is hash(p), computed ahead so its slot could be prefetched (see StlSpill::facets).
  uint32_t add(const float p[3], uint64_t h, const std::string& path) {
    if (count() >= kEmpty - 1) throw InputError(path + ": more than 4294967294 distinct vertices");
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    if (!finite) return append(p);
    if (2 * (count() + 1) > slots_.size()) grow();
    for (std::size_t s = h & mask_;; s = (s + 1) & mask_) {
      const uint32_t id = slots_[s];
      if (id == kEmpty) {
        slots_[s] = static_cast<uint32_t>(count());
        return append(p);
      }
      const float* q = &xyz[3 * std::size_t(id)];
      if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
        ++welded;
        return id;
      }
    }
  }
  /// Sizes the table and the positions for `vertices` distinct ones (a closed mesh has about half
  /// as many vertices as triangles), so neither is copied while it grows to that.
  void reserve(std::size_t vertices) {
    xyz.reserve(3 * vertices);
    std::size_t slots = slots_.size();
    while (slots < 2 * vertices) slots *= 2;
    if (slots != slots_.size()) {
      slots_.assign(slots, kEmpty);
      mask_ = slots - 1;
      rehash();
    }
  }
  void prefetch(uint64_t h) const { __builtin_prefetch(&slots_[h & mask_]); }
  static uint64_t hash(const float* p) {
    uint64_t h = bits(p[0]) * 0x9E3779B97F4A7C15ull ^ bits(p[1]) * 0xC2B2AE3D27D4EB4Full ^ bits(p[2]) * 0x165667B19E3779F9ull;
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ull;
    return h ^ (h >> 32);
  }
  std::size_t count() const { return xyz.size() / 3; }

  std::vector<float> xyz;
  uint64_t welded = 0;

 private:
  static constexpr uint32_t kEmpty = UINT32_MAX;
  static uint64_t bits(float f) { return f == 0.0f ? 0 : std::bit_cast<uint32_t>(f); }
  uint32_t append(const float p[3]) {
    xyz.insert(xyz.end(), p, p + 3);
    return static_cast<uint32_t>(count() - 1);
  }
  void grow() {
    slots_.assign(slots_.size() * 2, kEmpty);
    mask_ = slots_.size() - 1;
    rehash();
  }
  void rehash() {
    for (std::size_t id = 0; id < count(); ++id) {
      const float* p = &xyz[3 * id];
      if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) continue;
      std::size_t s = hash(p) & mask_;
      while (slots_[s] != kEmpty) s = (s + 1) & mask_;
      slots_[s] = static_cast<uint32_t>(id);
    }
  }
  std::vector<uint32_t> slots_;
  std::size_t mask_;
};

// Faces go to a side file in their final PLY form while the vertices are still being found; the
// spill is then the header, the vertices and that file.
class StlSpill {
 public:
  StlSpill(const std::string& path, const std::string& ply_path)
      : path_(path), ply_path_(ply_path), faces_{ply_path + ".faces." + std::to_string(::getpid())},
        face_file_(faces_.path, true) {}

  /// `n` triangles, 9 floats each: the table slots of a block of corners are fetched ahead, since
  /// the hash sends consecutive corners to random slots (a cache miss each otherwise).
  void triangles(const float* corners, std::size_t n) {
    constexpr std::size_t kBlock = 64;
    uint64_t h[3 * kBlock];
    for (std::size_t first = 0; first < n; first += kBlock) {
      const std::size_t m = std::min(kBlock, n - first);
      const float* c = corners + 9 * first;
      for (std::size_t k = 0; k < 3 * m; ++k) weld_.prefetch(h[k] = Welder::hash(c + 3 * k));
      for (std::size_t t = 0; t < m; ++t) {
        int32_t idx[3];
        for (int k = 0; k < 3; ++k) idx[k] = static_cast<int32_t>(weld_.add(c + 9 * t + 3 * k, h[3 * t + k], path_));
        spill::write_face(face_file_, idx, 3);
      }
      face_bytes_ += m * 13;
    }
    stats.input_faces += n;
    stats.input_vertices += 3 * n;
  }

  void expect_vertices(std::size_t n) { weld_.reserve(n); }

  void facet(const float* corners, uint8_t n) {
    int32_t idx[255];  // an ascii loop may have up to 255 vertices
    for (uint8_t k = 0; k < n; ++k) idx[k] = static_cast<int32_t>(weld_.add(corners + 3 * k, path_));
    spill::write_face(face_file_, idx, n);
    face_bytes_ += 1 + 4 * uint64_t(n);
    ++stats.input_faces;
    stats.input_vertices += n;
  }

  void finish() {
    face_file_.close();
    spill::VertexLayout layout;
    layout.count = weld_.count();
    stats.vertices = layout.count;
    stats.faces = stats.input_faces;
    stats.welded = weld_.welded;
    const spill::Remover partial{ply_path_ + ".tmp." + std::to_string(::getpid())};
    {
      BufferedFile out(partial.path, true);
      const std::string head = spill::header_text(
          layout, stats.faces, "converted by gravifix from STL " + std::filesystem::path(path_).filename().string());
      out.write(head.data(), head.size());
      out.write(weld_.xyz.data(), weld_.xyz.size() * sizeof(float));
      weld_.xyz = {};
      BufferedFile in(faces_.path, false);
      char buf[1 << 16];
      for (uint64_t left = face_bytes_; left > 0;) {
        const std::size_t k = std::min<uint64_t>(left, sizeof buf);
        if (!in.read(buf, k)) throw IoError(faces_.path + ": the side file of faces is shorter than written");
        out.write(buf, k);
        left -= k;
      }
      out.close();
    }
    spill::commit(partial.path, ply_path_);
  }

  ConvertStats stats;

 private:
  std::string path_, ply_path_;
  spill::Remover faces_;
  BufferedFile face_file_;
  uint64_t face_bytes_ = 0;  // written to face_file_
  Welder weld_;
};

void read_binary(const MappedFile& f, uint64_t n, StlSpill& out) {
  constexpr std::size_t kBlock = 4096;
  std::vector<float> corners(9 * kBlock);
  const char* d = f.data() + kBinaryHeader;
  spill::PageReleaser pages(f.data());
  for (uint64_t first = 0; first < n; first += kBlock, pages.read_up_to(d)) {
    const std::size_t m = std::min<uint64_t>(kBlock, n - first);
    for (std::size_t i = 0; i < m; ++i, d += kBinaryFacet)
      std::memcpy(&corners[9 * i], d + 12, 9 * sizeof(float));  // after the facet normal
    out.triangles(corners.data(), m);
  }
}

// solid NAME / facet normal nx ny nz / outer loop / vertex x y z (3 or more) / endloop / endfacet /
// endsolid NAME, any number of solids. A loop of other than three vertices is written as it is
// (the reader drops a face of fewer than three corners and fans a polygon).
void read_ascii(const MappedFile& f, const std::string& path, StlSpill& out) {
  spill::Lines lines(f.data(), f.data() + f.size());
  std::string_view line;
  uint64_t facet_line = 0;  // 0: not inside a facet
  std::vector<float> corners;
  auto fail = [&](const std::string& what) { throw PlyError(path, spill::at_line(lines.number()), what); };
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view key = spill::next_token(rest);
    if (key.empty()) continue;
    if (key == "vertex") {
      if (!facet_line) fail("a vertex outside a facet");
      float p[3];
      for (float& c : p) {
        const std::string_view tok = spill::next_token(rest);
        if (!spill::parse_number(tok, c)) fail("vertex coordinate " + spill::quoted(tok) + " is not a number");
      }
      if (corners.size() >= 3 * 255) fail("a facet with more than 255 vertices");
      corners.insert(corners.end(), p, p + 3);
    } else if (key == "facet") {
      if (facet_line) fail("a facet inside the facet of line " + std::to_string(facet_line) + " (no endfacet)");
      facet_line = lines.number();
      corners.clear();
    } else if (key == "endfacet") {
      if (!facet_line) fail("endfacet without a facet");
      out.facet(corners.data(), static_cast<uint8_t>(corners.size() / 3));
      facet_line = 0;
    } else if (key == "solid" || key == "endsolid") {
      if (facet_line) fail(std::string(key) + " inside the facet of line " + std::to_string(facet_line));
    } else if (key != "outer" && key != "endloop") {
      fail("unexpected " + spill::quoted(key) +
           " (an ascii STL has solid, facet, outer loop, vertex, endloop, endfacet, endsolid)");
    }
  }
  if (facet_line) fail("the file ends inside the facet of line " + std::to_string(facet_line));
}

bool starts_with_solid(const MappedFile& f) {
  std::size_t i = 0;
  while (i < f.size() && spill::is_space(f.data()[i])) ++i;
  return f.size() - i >= 5 && std::memcmp(f.data() + i, "solid", 5) == 0;
}

}  // namespace

// Binary when the size is exactly what the facet count at byte 80 says (binary files too may
// start with "solid"), else ascii when the text starts with "solid".
ConvertStats convert_stl(const MappedFile& f, const std::string& path, const std::string& ply_path) {
  uint32_t n = 0;
  if (f.size() >= kBinaryHeader) std::memcpy(&n, f.data() + 80, 4);
  const uint64_t need = kBinaryHeader + uint64_t(n) * kBinaryFacet;
  const bool binary = f.size() >= kBinaryHeader && need == f.size();
  if (!binary && !starts_with_solid(f)) {
    if (f.size() < kBinaryHeader)
      throw PlyError(path, "byte 0", "not an STL: " + std::to_string(f.size()) +
                                         " bytes, shorter than a binary STL header (84), and not an ascii STL (no \"solid\")");
    throw PlyError(path, "byte 80",
                   "not an STL: the binary header declares " + std::to_string(n) + " triangles, which take " +
                       std::to_string(need) + " bytes, but the file has " + std::to_string(f.size()) +
                       " (and it is not an ascii STL: no \"solid\")");
  }
  StlSpill out(path, ply_path);
  if (binary) out.expect_vertices(n / 2 + 16);  // the count is checked against the size: no garbage claim
  if (binary) read_binary(f, n, out);
  else read_ascii(f, path, out);
  if (out.stats.input_faces == 0) throw InputError(path + ": an STL with no facets: there is no surface");
  f.check_unchanged();
  out.finish();
  return out.stats;
}

}  // namespace gravifix::detail
