#include "ply_reader.hpp"
#include "core/memory.hpp"
#include "mesh_formats.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "core/errors.hpp"
#include "mapped_file.hpp"
#include "ply_layout.hpp"

namespace gravifix {

using namespace ply_layout;

namespace {

std::string byte_at(std::size_t offset) { return "byte " + std::to_string(offset); }

// ---------------------------------------------------------------------------------------------
// Binary body decoding.

class BinaryBody {
 public:
  BinaryBody(const char* data, std::size_t size, const PlyHeader& h, const std::string& file,
             const ReadOptions& opt, bool from_ascii)
      : d_(data),
        size_(size),
        h_(h),
        file_(file),
        opt_(opt),
        swap_((h.format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big)),
        from_ascii_(from_ascii) {}

  // Only the elements other than vertex and face, copied; the others skipped.
  void copy_extra(PlyData& out) {
    std::size_t pos = h_.body_offset;
    preflight();
    for (const PlyElement& e : h_.elements)
      pos = (e.name == "vertex" || e.name == "face") ? skip_element(e, pos) : copy_element(e, pos, out);
  }

  void decode(PlyData& out) {
    std::size_t pos = h_.body_offset;
    preflight();
    // Indices are checked against the declared vertex count, so a face element may come first.
    if (const PlyElement* v = h_.element("vertex")) vertex_count_ = v->count;
    has_vertex_element_ = h_.element("vertex") != nullptr;
    for (const PlyElement& e : h_.elements) {
      if (e.name == "vertex")
        pos = read_vertices(e, pos, out);
      else if (e.name == "face")
        pos = read_faces(e, pos, out);
      else
        pos = copy_element(e, pos, out);
    }
  }

 private:
  [[noreturn]] void fail(std::size_t at, const std::string& what) const {
    // A body converted from ascii has no meaningful byte offsets for the user.
    throw PlyError(file_, from_ascii_ ? std::string("body") : byte_at(at), what);
  }

  void need(std::size_t at, std::size_t bytes, const PlyElement& e, uint64_t record) const {
    if (bytes > size_ || at > size_ - bytes)
      fail(at, "body shorter than the header declares: element " + e.name + " record " +
                   std::to_string(record) + " of " + std::to_string(e.count) + " needs " +
                   std::to_string(bytes) + " bytes, the file ends at byte " + std::to_string(size_));
  }

  // Refuses counts that cannot fit in the file before anything is allocated: every record takes
  // at least the bytes of its scalars and list counts.
  void preflight() const {
    std::size_t min_total = 0;
    std::size_t pos = h_.body_offset;
    const std::size_t avail = size_ > pos ? size_ - pos : 0;
    for (const PlyElement& e : h_.elements) {
      std::size_t rec = 0;
      for (const auto& p : e.properties) rec += scalar_size(p.is_list ? p.count_type : p.type);
      if (rec == 0) continue;
      if (e.count > (avail - std::min(avail, min_total)) / rec)
        fail(pos + min_total, "body shorter than the header declares: element " + e.name + " declares " +
                                  std::to_string(e.count) + " records of at least " + std::to_string(rec) +
                                  " bytes, but only " + std::to_string(avail - std::min(avail, min_total)) +
                                  " bytes remain in the file");
      min_total += e.count * rec;
    }
  }

  // Walks one record with list properties; returns the offset after it. `offsets` receives the
  // start of each property (the count, for lists).
  std::size_t walk_record(const PlyElement& e, std::size_t pos, uint64_t record, std::size_t* offsets) const {
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      if (offsets) offsets[k] = pos;
      if (!p.is_list) {
        need(pos, scalar_size(p.type), e, record);
        pos += scalar_size(p.type);
        continue;
      }
      std::size_t cs = scalar_size(p.count_type);
      need(pos, cs, e, record);
      int64_t n = load_int(d_ + pos, p.count_type, swap_);
      if (n < 0) fail(pos, "element " + e.name + " record " + std::to_string(record) + ": list " + p.name +
                               " has a negative length " + std::to_string(n));
      pos += cs;
      std::size_t bytes = static_cast<std::size_t>(n) * scalar_size(p.type);
      need(pos, bytes, e, record);
      pos += bytes;
    }
    return pos;
  }

  std::size_t skip_element(const PlyElement& e, std::size_t pos) const {
    if (std::size_t rs = e.fixed_record_size(); rs > 0 || e.properties.empty()) {
      need(pos, e.count * rs, e, 0);
      return pos + e.count * rs;
    }
    for (uint64_t r = 0; r < e.count; ++r) pos = walk_record(e, pos, r, nullptr);
    return pos;
  }

  // An element the mesh does not use, kept as little-endian bytes for the clean mesh.
  std::size_t copy_element(const PlyElement& e, std::size_t pos, PlyData& out) const {
    const std::size_t end = skip_element(e, pos);
    RawElement x{e, std::vector<char>(d_ + pos, d_ + end)};
    if (swap_) {
      char* b = x.bytes.data();
      std::size_t at = 0;
      auto flip = [&](std::size_t n) {
        std::reverse(b + at, b + at + n);
        at += n;
      };
      for (uint64_t r = 0; r < e.count; ++r)
        for (const auto& p : e.properties) {
          if (!p.is_list) {
            flip(scalar_size(p.type));
            continue;
          }
          const auto n = static_cast<std::size_t>(load_int(b + at, p.count_type, true));
          flip(scalar_size(p.count_type));
          for (std::size_t k = 0; k < n; ++k) flip(scalar_size(p.type));
        }
    }
    out.extra_elements.push_back(std::move(x));
    return end;
  }

  std::size_t read_vertices(const PlyElement& e, std::size_t pos, PlyData& out) {
    const VertexLayout L = vertex_layout(e, file_);
    if (e.count >= std::numeric_limits<uint32_t>::max())
      fail(pos, "element vertex declares " + std::to_string(e.count) +
                    " vertices, more than 32-bit face indices can address");
    const std::size_t n = e.count;
    IndexedMesh& m = out.mesh;
    m.double_precision = L.double_coordinates();
    const bool color = L.rgba[0].property >= 0;
    m.positions.reserve(3 * n);
    advise_huge_pages(m.positions.data(), 3 * n * sizeof(double));
    m.positions.resize(3 * n);
    if (color) {
      m.colors.reserve(4 * n);
      advise_huge_pages(m.colors.data(), 4 * n);
      m.colors.resize(4 * n);
    }
    const bool quality = L.quality.property >= 0;
    if (quality) m.quality.resize(n);
    const bool kept = !L.kept.empty();
    if (kept) {
      m.attributes = block_layout(e, L.kept);
      m.attributes.bytes.resize(n * m.attributes.stride);
    }
    out.stats.has_colors = color;
    out.stats.has_normals = L.has_normals;

    auto decode_one = [&](std::size_t i, const char* rec, const std::size_t* offs) {
      for (int c = 0; c < 3; ++c) {
        const Field& f = L.xyz[c];
        m.positions[3 * i + c] = load_real(rec + (offs ? offs[f.property] : f.offset), f.type, swap_);
      }
      if (color) {
        for (int c = 0; c < 4; ++c) {
          const Field& f = L.rgba[c];
          m.colors[4 * i + c] =
              f.property < 0 ? 255
                             : to_color_byte(load_real(rec + (offs ? offs[f.property] : f.offset), f.type, swap_),
                                             f.type);
        }
      }
      if (quality) {
        const Field& f = L.quality;
        m.quality[i] = static_cast<float>(load_real(rec + (offs ? offs[f.property] : f.offset), f.type, swap_));
      }
      if (kept) copy_fields(rec, offs, L.kept, swap_, m.attributes.of(i));
    };

    const std::size_t rs = e.fixed_record_size();
    if (rs > 0) {
      need(pos, n * rs, e, 0);
      const char* base = d_ + pos;
      // The common layout (float x y z, then anything, no byte swap) skips the per-value type switch.
      bool uchar_color = true;
      for (const Field& f : L.rgba) uchar_color &= f.property < 0 || f.type == PlyScalar::uint8;
      const bool float_xyz = !swap_ && (!color || uchar_color) && !quality && L.xyz[0].type == PlyScalar::float32 &&
                             L.xyz[1].type == PlyScalar::float32 && L.xyz[2].type == PlyScalar::float32;
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const auto& r) {
        if (float_xyz) {
          double* out_p = m.positions.data();
          for (std::size_t i = r.begin(); i < r.end(); ++i)
            for (int c = 0; c < 3; ++c) {
              float f;
              std::memcpy(&f, base + i * rs + L.xyz[c].offset, 4);
              out_p[3 * i + c] = f;
            }
          if (color)
            for (std::size_t i = r.begin(); i < r.end(); ++i)
              for (int c = 0; c < 4; ++c)
                m.colors[4 * i + c] = L.rgba[c].property < 0 ? 255 : static_cast<uint8_t>(base[i * rs + L.rgba[c].offset]);
          if (kept)
            for (std::size_t i = r.begin(); i < r.end(); ++i) copy_fields(base + i * rs, nullptr, L.kept, false, m.attributes.of(i));
          return;
        }
        for (std::size_t i = r.begin(); i < r.end(); ++i) decode_one(i, base + i * rs, nullptr);
      });
      pos += n * rs;
    } else {
      // Offsets are relative to the record start so decode_one can add them to `rec`.
      std::vector<std::size_t> offs(e.properties.size());
      for (std::size_t i = 0; i < n; ++i) {
        std::size_t next = walk_record(e, pos, i, offs.data());
        for (auto& o : offs) o -= pos;
        decode_one(i, d_ + pos, offs.data());
        pos = next;
      }
    }
    uint64_t nonfinite = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(m.positions[3 * i]) || !std::isfinite(m.positions[3 * i + 1]) ||
          !std::isfinite(m.positions[3 * i + 2]))
        ++nonfinite;
    out.stats.nonfinite_vertices = nonfinite;
    vertex_count_ = n;
    return pos;
  }

  // Appends one polygon, fan-triangulated; indices are checked against the vertex count.
  void emit_polygon(const int64_t* idx, std::size_t n, uint64_t record, std::size_t at, PlyData& out) {
    if (n < 3) {
      ++out.stats.faces_too_short;
      return;
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (idx[k] < 0 || static_cast<uint64_t>(idx[k]) >= vertex_count_) {
        if (opt_.strict_indices)
          fail(at, "face record " + std::to_string(record) + ": vertex index " + std::to_string(idx[k]) +
                       " is out of range [0, " + std::to_string(vertex_count_) + ")");
        ++out.stats.invalid_faces;
        return;
      }
    }
    if (n > 3) ++out.stats.polygons_triangulated;
    auto& t = out.mesh.triangles;
    for (std::size_t k = 1; k + 1 < n; ++k) {
      t.push_back(static_cast<uint32_t>(idx[0]));
      t.push_back(static_cast<uint32_t>(idx[k]));
      t.push_back(static_cast<uint32_t>(idx[k + 1]));
    }
  }

  // When every face record is "3 i j k" with in-range indices, records sit at a fixed 13-byte
  // stride and can be decoded in parallel. Returns false (having written nothing) otherwise, and
  // the sequential path takes over.
  bool parallel_triangles(const PlyElement& e, std::size_t pos, PlyData& out) const {
    const std::size_t n = e.count;
    if (n == 0 || n > (size_ - std::min(pos, size_)) / 13) return false;
    auto& tri = out.mesh.triangles;
    tri.resize(3 * n);
    const char* base = d_ + pos;
    const uint32_t limit = static_cast<uint32_t>(vertex_count_);
    std::atomic<bool> regular{true};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const auto& r) {
      uint32_t* t = tri.data();
      bool ok = true;
      for (std::size_t i = r.begin(); i < r.end() && ok; ++i) {
        const char* rec = base + 13 * i;
        uint32_t v[3];
        std::memcpy(v, rec + 1, 12);
        ok = rec[0] == 3 && v[0] < limit && v[1] < limit && v[2] < limit;
        t[3 * i] = v[0], t[3 * i + 1] = v[1], t[3 * i + 2] = v[2];
      }
      if (!ok) regular = false;
    });
    if (!regular) tri.clear();
    return regular;
  }

  std::size_t read_faces(const PlyElement& e, std::size_t pos, PlyData& out) {
    out.stats.has_face_element = true;
    const int li = face_list_property(e);
    if (li < 0) throw PlyError(file_, "header", "element face has no vertex_indices list property");
    const PlyProperty& lp = e.properties[li];
    if (!lp.is_list) throw PlyError(file_, "header", "face property " + lp.name + " must be a list");
    if (is_float(lp.type))
      throw PlyError(file_, "header", "face property " + lp.name + " has a floating-point index type");
    if (!has_vertex_element_ && e.count > 0)
      throw PlyError(file_, "header", "element face has records but there is no vertex element");
    auto& tri = out.mesh.triangles;
    // A triangle record takes at least 13 bytes in the common layout; a file of empty lists must not
    // make us reserve 12 bytes per file byte.
    tri.reserve(3 * std::min<uint64_t>(e.count, (size_ - std::min(pos, size_)) / 13 + 1));
    advise_huge_pages(tri.data(), tri.capacity() * sizeof(uint32_t));
    // The hole-filling mark gravifix writes ("filled"), read back so it survives a round trip.
    int flag_prop = e.find("filled");
    if (flag_prop >= 0 && e.properties[flag_prop].is_list) flag_prop = -1;
    auto& flags = out.mesh.face_flags;
    const std::vector<Field> face_kept = kept_fields(e, {li, flag_prop});
    PropertyBlock& fa = out.mesh.face_attributes;
    if (!face_kept.empty()) fa = block_layout(e, face_kept);

    // Fast path for the overwhelmingly common layout: only the index list, uchar count, 32-bit
    // native-endian indices. Everything else takes the general walk below.
    const bool fast = flag_prop < 0 && e.properties.size() == 1 && lp.count_type == PlyScalar::uint8 &&
                      (lp.type == PlyScalar::int32 || lp.type == PlyScalar::uint32) && !swap_;
    int64_t idx_buf[64];
    std::vector<int64_t> idx_big;
    if (fast && parallel_triangles(e, pos, out)) return pos + 13 * e.count;
    if (fast) {
      const bool is_signed = lp.type == PlyScalar::int32;
      const uint32_t limit = static_cast<uint32_t>(vertex_count_);
      for (uint64_t r = 0; r < e.count; ++r) {
        if (pos >= size_) need(pos, 1, e, r);
        const uint8_t cnt = static_cast<uint8_t>(d_[pos]);
        if (cnt == 3 && size_ - pos >= 13) {
          uint32_t v[3];
          std::memcpy(v, d_ + pos + 1, 12);
          // With unsigned comparison a negative int32 index is also >= limit.
          if (v[0] < limit && v[1] < limit && v[2] < limit) {
            tri.insert(tri.end(), v, v + 3);
            pos += 13;
            continue;
          }
          for (int k = 0; k < 3; ++k) idx_buf[k] = is_signed ? int64_t(int32_t(v[k])) : int64_t(v[k]);
          emit_polygon(idx_buf, 3, r, pos, out);
          pos += 13;
          continue;
        }
        need(pos + 1, std::size_t(cnt) * 4, e, r);
        int64_t* idx = cnt <= 64 ? idx_buf : (idx_big.resize(cnt), idx_big.data());
        for (int k = 0; k < cnt; ++k) idx[k] = load_int(d_ + pos + 1 + 4 * k, lp.type, false);
        emit_polygon(idx, cnt, r, pos, out);
        pos += 1 + std::size_t(cnt) * 4;
      }
      return pos;
    }

    std::vector<std::size_t> offs(e.properties.size());
    const std::size_t is = scalar_size(lp.type);
    const std::size_t cs = scalar_size(lp.count_type);
    for (uint64_t r = 0; r < e.count; ++r) {
      std::size_t next = walk_record(e, pos, r, offs.data());
      const std::size_t at = offs[li];
      const std::size_t cnt = static_cast<std::size_t>(load_int(d_ + at, lp.count_type, swap_));
      int64_t* idx = cnt <= 64 ? idx_buf : (idx_big.resize(cnt), idx_big.data());
      for (std::size_t k = 0; k < cnt; ++k) idx[k] = load_int(d_ + at + cs + k * is, lp.type, swap_);
      const std::size_t before = tri.size();
      emit_polygon(idx, cnt, r, at, out);
      if (flag_prop >= 0) {
        const auto flag = static_cast<uint8_t>(load_int(d_ + offs[flag_prop], e.properties[flag_prop].type, swap_));
        flags.insert(flags.end(), (tri.size() - before) / 3, flag);
      }
      if (!face_kept.empty()) {
        for (auto& o : offs) o -= pos;
        for (std::size_t t = before; t < tri.size(); t += 3) {  // each triangle of a polygon gets its values
          fa.bytes.resize(fa.bytes.size() + fa.stride);
          copy_fields(d_ + pos, offs.data(), face_kept, swap_, fa.bytes.data() + fa.bytes.size() - fa.stride);
        }
      }
      pos = next;
    }
    return pos;
  }

  const char* d_;
  std::size_t size_;
  const PlyHeader& h_;
  const std::string& file_;
  const ReadOptions& opt_;
  bool swap_;
  bool from_ascii_;
  uint64_t vertex_count_ = 0;
  bool has_vertex_element_ = false;
};

// ---------------------------------------------------------------------------------------------
// Ascii → binary conversion, shared by the in-memory path (small files) and the spill file (large
// ones), so there is one decoder for both encodings.

class MemorySink {
 public:
  // Binary is rarely larger than its ascii text (a value and its separator take at least as many
  // characters as bytes, except one-digit doubles): reserving the text size avoids regrowth.
  explicit MemorySink(std::size_t expected) {
    buf_.reserve(expected);
    advise_huge_pages(buf_.data(), expected);
  }
  void write(const void* p, std::size_t n) {
    const std::size_t at = buf_.size();
    buf_.resize(at + n);
    std::memcpy(buf_.data() + at, p, n);
  }
  std::vector<char>& buffer() { return buf_; }

 private:
  std::vector<char> buf_;
};

class FileSink {
 public:
  explicit FileSink(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "wb")) {
    if (!f_) throw IoError(path + ": cannot create the spill file: " + std::strerror(errno));
    buf_.reserve(kBuffer);
  }
  ~FileSink() {
    if (f_) std::fclose(f_);
  }
  void write(const void* p, std::size_t n) {
    const std::size_t at = buf_.size();
    buf_.resize(at + n);
    std::memcpy(buf_.data() + at, p, n);
    if (buf_.size() >= kBuffer) flush();
  }
  void close() {
    flush();
    if (std::fclose(f_) != 0) {
      f_ = nullptr;
      throw IoError(path_ + ": cannot write the spill file (disk full?)");
    }
    f_ = nullptr;
  }

 private:
  void flush() {
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
      throw IoError(path_ + ": cannot write the spill file (disk full?): " + std::strerror(errno));
    buf_.clear();
  }
  static constexpr std::size_t kBuffer = 1 << 20;
  std::string path_;
  std::FILE* f_;
  std::vector<char> buf_;
};

class AsciiTokens {
 public:
  AsciiTokens(const char* begin, const char* end, std::size_t first_line)
      : p_(begin), end_(end), line_(first_line) {}

  bool next(std::string_view& tok) {
    while (p_ < end_) {
      char c = *p_;
      if (c == '\n') ++line_;
      else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') break;
      ++p_;
    }
    if (p_ >= end_) return false;
    const char* s = p_;
    while (p_ < end_ && *p_ != ' ' && *p_ != '\n' && *p_ != '\t' && *p_ != '\r') ++p_;
    tok = std::string_view(s, static_cast<std::size_t>(p_ - s));
    return true;
  }
  std::size_t line() const { return line_; }

 private:
  const char* p_;
  const char* end_;
  std::size_t line_;
};

template <class Sink>
class AsciiConverter {
 public:
  AsciiConverter(const char* data, std::size_t size, const PlyHeader& h, const std::string& file,
                 const ReadOptions& opt, Sink& sink)
      : tokens_(data + h.body_offset, data + size, h.header_lines + 1), h_(h), file_(file), opt_(opt), sink_(sink) {}

  void convert() {
    const PlyElement* ve = h_.element("vertex");
    const uint64_t nv = ve ? ve->count : 0;
    for (const PlyElement& e : h_.elements) {
      const int li = e.name == "face" ? face_list_property(e) : -1;
      for (uint64_t r = 0; r < e.count; ++r) {
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          const PlyProperty& p = e.properties[k];
          if (!p.is_list) {
            value(p.type, e, r, p.name);
            continue;
          }
          const int64_t n = integer(p.count_type, e, r, p.name);
          if (n < 0) fail("element " + e.name + " record " + std::to_string(r) + ": list " + p.name +
                          " has a negative length " + std::to_string(n));
          const bool check = opt_.strict_indices && static_cast<int>(k) == li;
          for (int64_t j = 0; j < n; ++j) {
            if (check) {
              int64_t v = integer(p.type, e, r, p.name);
              if (v < 0 || static_cast<uint64_t>(v) >= nv)
                fail("face record " + std::to_string(r) + ": vertex index " + std::to_string(v) +
                     " is out of range [0, " + std::to_string(nv) + ")");
            } else {
              value(p.type, e, r, p.name);
            }
          }
        }
      }
    }
    std::string_view extra;
    if (tokens_.next(extra))
      fail("unexpected value \"" + std::string(extra.substr(0, 40)) +
           "\" after the last element: the body holds more values than the header declares");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw PlyError(file_, "line " + std::to_string(tokens_.line()), what);
  }

  std::string_view token(const PlyElement& e, uint64_t r, const std::string& prop) {
    std::string_view t;
    if (!tokens_.next(t))
      fail("unexpected end of file: element " + e.name + " record " + std::to_string(r) + " of " +
           std::to_string(e.count) + " (property " + prop + ") is missing");
    return t;
  }

  template <class T>
  void put(T v) {
    sink_.write(&v, sizeof v);
  }

  // Parses an integer token (an integral float like "3.0" is accepted), checks its range for the
  // type, writes it, returns it.
  int64_t integer(PlyScalar type, const PlyElement& e, uint64_t r, const std::string& prop) {
    std::string_view t = token(e, r, prop);
    int64_t v = 0;
    auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size()) {
      double d = 0;
      auto [end2, ec2] = std::from_chars(t.data(), t.data() + t.size(), d);
      if (ec2 != std::errc() || end2 != t.data() + t.size() || d != std::floor(d) || std::abs(d) > 9e18)
        fail("expected an integer for property " + prop + " of element " + e.name + " record " +
             std::to_string(r) + ", found \"" + std::string(t.substr(0, 40)) + "\"");
      v = static_cast<int64_t>(d);
    }
    int64_t lo = 0, hi = 0;
    switch (type) {
      case PlyScalar::int8: lo = INT8_MIN, hi = INT8_MAX; break;
      case PlyScalar::uint8: lo = 0, hi = UINT8_MAX; break;
      case PlyScalar::int16: lo = INT16_MIN, hi = INT16_MAX; break;
      case PlyScalar::uint16: lo = 0, hi = UINT16_MAX; break;
      case PlyScalar::int32: lo = INT32_MIN, hi = INT32_MAX; break;
      case PlyScalar::uint32: lo = 0, hi = UINT32_MAX; break;
      default: lo = INT64_MIN, hi = INT64_MAX; break;
    }
    if (v < lo || v > hi)
      fail("value " + std::to_string(v) + " of property " + prop + " of element " + e.name + " record " +
           std::to_string(r) + " does not fit its type " + std::string(to_string(type)));
    switch (type) {
      case PlyScalar::int8: put(static_cast<int8_t>(v)); break;
      case PlyScalar::uint8: put(static_cast<uint8_t>(v)); break;
      case PlyScalar::int16: put(static_cast<int16_t>(v)); break;
      case PlyScalar::uint16: put(static_cast<uint16_t>(v)); break;
      case PlyScalar::int32: put(static_cast<int32_t>(v)); break;
      case PlyScalar::uint32: put(static_cast<uint32_t>(v)); break;
      case PlyScalar::float32: put(static_cast<float>(v)); break;
      case PlyScalar::float64: put(static_cast<double>(v)); break;
    }
    return v;
  }

  void value(PlyScalar type, const PlyElement& e, uint64_t r, const std::string& prop) {
    if (!is_float(type)) {
      integer(type, e, r, prop);
      return;
    }
    std::string_view t = token(e, r, prop);
    double d = 0;
    const char* b = t.data();
    if (!t.empty() && t[0] == '+') ++b;  // from_chars rejects a leading '+', some writers emit it
    auto [end, ec] = std::from_chars(b, t.data() + t.size(), d);
    if (ec == std::errc::result_out_of_range) {
      d = std::strtod(std::string(t).c_str(), nullptr);  // overflow → ±inf, underflow → 0: keep it
    } else if (ec != std::errc() || end != t.data() + t.size()) {
      fail("expected a number for property " + prop + " of element " + e.name + " record " +
           std::to_string(r) + ", found \"" + std::string(t.substr(0, 40)) + "\"");
    }
    if (type == PlyScalar::float32) put(static_cast<float>(d));
    else put(d);
  }

  AsciiTokens tokens_;
  const PlyHeader& h_;
  const std::string& file_;
  const ReadOptions& opt_;
  Sink& sink_;
};

std::string binary_header_text(const PlyHeader& h) {
  std::string s = "ply\nformat binary_little_endian 1.0\n";
  for (const auto& c : h.comments) s += "comment " + c + "\n";
  for (const auto& e : h.elements) {
    s += "element " + e.name + " " + std::to_string(e.count) + "\n";
    for (const auto& p : e.properties) {
      if (p.is_list)
        s += "property list " + std::string(to_string(p.count_type)) + " " + std::string(to_string(p.type)) + " " +
             p.name + "\n";
      else
        s += "property " + std::string(to_string(p.type)) + " " + p.name + "\n";
    }
  }
  s += "end_header\n";
  return s;
}

// The header as the decoder must see it after conversion: same elements, little-endian body.
PlyHeader converted_header(const PlyHeader& h, std::size_t body_offset) {
  PlyHeader b = h;
  b.format = PlyFormat::binary_little_endian;
  b.body_offset = body_offset;
  return b;
}

std::string spill_path(const ReadOptions& opt) {
  static std::atomic<unsigned> counter{0};
  std::string dir = opt.temp_dir;
  if (dir.empty()) {
    const char* t = std::getenv("TMPDIR");
    dir = t && *t ? t : "/tmp";
  }
  return (std::filesystem::path(dir) /
          ("gravifix-spill-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".ply"))
      .string();
}

// Removes the spill file however the read ends.
struct FileRemover {
  std::string path;
  ~FileRemover() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

}  // namespace

PlyHeader read_ply_header(const std::string& path) {
  if (const MeshFormat mf = mesh_format_of(path); mf != MeshFormat::ply) return declared_header(path, mf);
  MappedFile f(path);
  return read_checked(f, [&] { return parse_ply_header(f.data(), f.size(), path); });
}

namespace {

PlyData read_mapped_ply(const MappedFile& f, const std::string& path, const ReadOptions& options) {
  PlyData out;
  out.header = parse_ply_header(f.data(), f.size(), path);
  out.stats.file_bytes = f.size();
  f.advise_sequential(out.header.body_offset, f.size());

  if (out.header.format != PlyFormat::ascii) {
    BinaryBody(f.data(), f.size(), out.header, path, options, false).decode(out);
    return out;
  }
  const std::size_t body_bytes = f.size() - out.header.body_offset;
  if (body_bytes < options.ascii_spill_bytes) {
    MemorySink sink(body_bytes + 4096);
    const std::string head = binary_header_text(out.header);
    sink.write(head.data(), head.size());
    AsciiConverter<MemorySink>(f.data(), f.size(), out.header, path, options, sink).convert();
    PlyHeader bh = converted_header(out.header, head.size());
    BinaryBody(sink.buffer().data(), sink.buffer().size(), bh, path, options, true).decode(out);
    return out;
  }
  FileRemover spill{spill_path(options)};
  {
    FileSink sink(spill.path);
    const std::string head = binary_header_text(out.header);
    sink.write(head.data(), head.size());
    AsciiConverter<FileSink>(f.data(), f.size(), out.header, path, options, sink).convert();
    sink.close();
  }
  MappedFile sf(spill.path);
  PlyHeader bh = parse_ply_header(sf.data(), sf.size(), spill.path);
  BinaryBody(sf.data(), sf.size(), bh, path, options, true).decode(out);
  out.stats.spilled = true;
  return out;
}

}  // namespace

std::vector<RawElement> read_extra_elements(const char* data, std::size_t size, const PlyHeader& header,
                                            const std::string& file) {
  PlyData out;
  const ReadOptions options;
  BinaryBody(data, size, header, file, options, false).copy_extra(out);
  return std::move(out.extra_elements);
}

PlyData read_ply(const std::string& path, const ReadOptions& options) {
  if (const MeshFormat mf = mesh_format_of(path); mf != MeshFormat::ply) {
    FileRemover spill{options.keep_converted.empty() ? spill_path(options) : options.keep_converted};
    ConvertOptions co;
    co.strict_indices = options.strict_indices;
    convert_to_ply(path, mf, spill.path, co);
    std::error_code ec;
    const uint64_t bytes = std::filesystem::file_size(path, ec);
    PlyData out;
    {
      MappedFile sf(spill.path);
      out = read_mapped_ply(sf, path, options);  // a well-formed spill: errors would name the input
    }
    out.stats.file_bytes = bytes;
    out.stats.converted_from = to_string(mf);
    if (!options.keep_converted.empty()) spill.path.clear();  // read completely: it stays
    return out;
  }
  MappedFile f(path);
  return read_checked(f, [&] { return read_mapped_ply(f, path, options); });
}

void convert_ascii_to_binary(const std::string& ascii_path, const std::string& binary_path) {
  MappedFile f(ascii_path);
  PlyHeader h = parse_ply_header(f.data(), f.size(), ascii_path);
  if (h.format != PlyFormat::ascii)
    throw PlyError(ascii_path, "header line 2", "expected an ascii PLY to convert, found " +
                                                    std::string(to_string(h.format)));
  ReadOptions opt;
  // Written under a temporary name and renamed when complete: no half-written output.
  FileRemover partial{binary_path + ".tmp." + std::to_string(::getpid())};
  read_checked(f, [&] {
    FileSink sink(partial.path);
    const std::string head = binary_header_text(h);
    sink.write(head.data(), head.size());
    AsciiConverter<FileSink>(f.data(), f.size(), h, ascii_path, opt, sink).convert();
    sink.close();
    return 0;
  });
  std::error_code ec;
  std::filesystem::rename(partial.path, binary_path, ec);
  if (ec) throw IoError(binary_path + ": cannot rename the finished output into place: " + ec.message());
}

}  // namespace gravifix
