#include "mapped_ply.hpp"
#include "mesh_formats.hpp"

#include <cstring>

#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <limits>
#include <vector>

#include "core/errors.hpp"
#include "mapped_file.hpp"
#include "ply_layout.hpp"
#include "ply_reader.hpp"

namespace gravifix {

using namespace ply_layout;

namespace {

std::string at_byte(std::size_t b) { return "byte " + std::to_string(b); }

}  // namespace

void MappedPly::check_unchanged() const { file_->check_unchanged(); }

MappedPly::MappedPly(const std::string& path, const std::string& temp_dir, const std::string& converted) : path_(path) {
  if (mesh_format_of(path) != MeshFormat::ply && !converted.empty()) {
    spill_ = converted;
    keep_spill_ = true;
    file_ = std::make_unique<MappedFile>(spill_);
    header_ = parse_ply_header(file_->data(), file_->size(), path);
  } else if (const MeshFormat mf = mesh_format_of(path); mf != MeshFormat::ply) {
    // An STL or OBJ is streamed once into a binary spill, which is what is read (mesh_formats.hpp).
    namespace fs = std::filesystem;
    const fs::path dir = temp_dir.empty() ? fs::temp_directory_path() : fs::path(temp_dir);
    static std::atomic<unsigned> counter{0};  // two views of one input in one folder get two spills
    const std::string spill = (dir / (fs::path(path).stem().string() + ".converted." + std::to_string(::getpid()) + "-" +
                                      std::to_string(counter++) + ".ply")).string();
    convert_to_ply(path, mf, spill);
    spill_ = spill;
    try {
      file_ = std::make_unique<MappedFile>(spill_);
      header_ = parse_ply_header(file_->data(), file_->size(), path);
    } catch (...) {
      std::error_code ec;
      fs::remove(spill_, ec);  // the destructor does not run for a constructor that throws
      throw;
    }
  } else {
    file_ = std::make_unique<MappedFile>(path);
    header_ = parse_ply_header(file_->data(), file_->size(), path);
  }
  if (header_.format == PlyFormat::ascii) {
    namespace fs = std::filesystem;
    const fs::path dir = temp_dir.empty() ? fs::temp_directory_path() : fs::path(temp_dir);
    spill_ = (dir / (fs::path(path).stem().string() + ".spill." + std::to_string(::getpid()) + ".ply")).string();
    file_.reset();
    convert_ascii_to_binary(path, spill_);
    file_ = std::make_unique<MappedFile>(spill_);
    header_ = parse_ply_header(file_->data(), file_->size(), path);
  }
  swap_ = header_.format == PlyFormat::binary_big_endian;
  const int vi = header_.element_index("vertex");
  if (vi < 0) throw PlyError(path, "header", "no vertex element");
  face_element_ = header_.element_index("face");
  has_face_element_ = face_element_ >= 0;
  // Element offsets: walk the elements before the vertex and face elements.
  std::size_t pos = header_.body_offset;
  const char* d = file_->data();
  const std::size_t size = file_->size();
  auto need = [&](std::size_t at, std::size_t bytes, const PlyElement& e) {
    if (at + bytes > size || at + bytes < at)
      throw PlyError(path, at_byte(size), "body shorter than the header declares (element " + e.name + ")");
  };
  for (int k = 0; k < static_cast<int>(header_.elements.size()); ++k) {
    const PlyElement& e = header_.elements[k];
    if (k == vi) vertex_begin_ = pos;
    if (k == face_element_) face_begin_ = pos;
    if (k == face_element_ && k > vi) break;  // nothing after the faces is needed
    if (std::size_t rs = e.fixed_record_size(); rs > 0 || e.properties.empty()) {
      need(pos, e.count * rs, e);
      pos += e.count * rs;
      continue;
    }
    if (k == vi) throw InputError(path + ": vertex records with list properties are not supported by run");
    for (uint64_t r = 0; r < e.count; ++r)
      for (const auto& p : e.properties) {
        if (!p.is_list) {
          need(pos, scalar_size(p.type), e);
          pos += scalar_size(p.type);
          continue;
        }
        need(pos, scalar_size(p.count_type), e);
        const int64_t n = load_int(d + pos, p.count_type, swap_);
        if (n < 0) throw PlyError(path, at_byte(pos), "element " + e.name + ": negative list length");
        pos += scalar_size(p.count_type);
        need(pos, std::size_t(n) * scalar_size(p.type), e);
        pos += std::size_t(n) * scalar_size(p.type);
      }
    if (k == face_element_ && k > vi) break;
  }
  const PlyElement& ve = header_.elements[vi];
  nv_ = ve.count;
  if (nv_ >= std::numeric_limits<uint32_t>::max())
    throw PlyError(path, "header", "more vertices than 32-bit indices can address");
  vertex_stride_ = ve.fixed_record_size();
  need(vertex_begin_, nv_ * vertex_stride_, ve);
  const VertexLayout L = vertex_layout(ve, path);
  auto copy = [](const ply_layout::Field& f) { return Field{f.property, f.type, f.offset}; };
  for (int c = 0; c < 3; ++c) xyz_[c] = copy(L.xyz[c]);
  for (int c = 0; c < 4; ++c) rgba_[c] = copy(L.rgba[c]);
  q_ = copy(L.quality);
  for (const auto& f : L.kept) kept_.push_back(copy(f));
  attributes_ = block_layout(ve, L.kept);
  color_ = rgba_[0].property >= 0;
  quality_ = q_.property >= 0;
  double_ = L.double_coordinates();
  auto side_by_side = [&](PlyScalar t, std::size_t bytes) {
    return !swap_ && xyz_[0].type == t && xyz_[1].type == t && xyz_[2].type == t &&
           xyz_[1].offset == xyz_[0].offset + bytes && xyz_[2].offset == xyz_[0].offset + 2 * bytes;
  };
  packed_ = side_by_side(PlyScalar::float32, 4) ? Packed::float3 : side_by_side(PlyScalar::float64, 8) ? Packed::double3 : Packed::no;
  if (has_face_element_) {
    nf_ = header_.elements[face_element_].count;
    face_list_ = face_list_property(header_.elements[face_element_]);
    if (face_list_ < 0 || !header_.elements[face_element_].properties[face_list_].is_list)
      throw PlyError(path, "header", "element face has no vertex_indices list");
    const PlyElement& fe = header_.elements[face_element_];
    int flag = fe.find("filled");  // the mark gravifix writes, not an attribute (as read_ply reads it)
    if (flag >= 0 && fe.properties[flag].is_list) flag = -1;
    const std::vector<ply_layout::Field> kept = kept_fields(fe, {face_list_, flag});
    for (const auto& f : kept) face_kept_.push_back(copy(f));
    face_attributes_ = block_layout(fe, kept);
  }
}

MappedPly::~MappedPly() {
  file_.reset();
  if (!spill_.empty() && !keep_spill_) {
    std::error_code ec;
    std::filesystem::remove(spill_, ec);
  }
}

uint64_t MappedPly::file_bytes() const { return file_->size(); }

void MappedPly::position(uint64_t v, double p[3]) const {
  const char* rec = file_->data() + vertex_begin_ + v * vertex_stride_;
  if (packed_ == Packed::float3) {
    float f[3];
    std::memcpy(f, rec + xyz_[0].offset, sizeof f);
    p[0] = f[0], p[1] = f[1], p[2] = f[2];
    return;
  }
  if (packed_ == Packed::double3) {
    std::memcpy(p, rec + xyz_[0].offset, 3 * sizeof(double));
    return;
  }
  for (int c = 0; c < 3; ++c) p[c] = load_real(rec + xyz_[c].offset, xyz_[c].type, swap_);
}

void MappedPly::color(uint64_t v, uint8_t rgba[4]) const {
  const char* rec = file_->data() + vertex_begin_ + v * vertex_stride_;
  for (int c = 0; c < 4; ++c)
    rgba[c] = rgba_[c].property < 0 ? 255
                                    : to_color_byte(load_real(rec + rgba_[c].offset, rgba_[c].type, swap_), rgba_[c].type);
}

float MappedPly::quality(uint64_t v) const {
  const char* rec = file_->data() + vertex_begin_ + v * vertex_stride_;
  return static_cast<float>(load_real(rec + q_.offset, q_.type, swap_));
}

void MappedPly::attributes(uint64_t v, uint8_t* out) const {
  const char* rec = file_->data() + vertex_begin_ + v * vertex_stride_;
  for (const Field& f : kept_) {
    const std::size_t n = scalar_size(f.type);
    if (swap_)
      for (std::size_t k = 0; k < n; ++k) out[k] = static_cast<uint8_t>(rec[f.offset + n - 1 - k]);
    else
      std::memcpy(out, rec + f.offset, n);
    out += n;
  }
}

std::vector<RawElement> MappedPly::extra_elements() const {
  bool any = false;  // else no walk over the faces
  for (const PlyElement& e : header_.elements) any |= e.name != "vertex" && e.name != "face";
  if (!any) return {};
  return read_extra_elements(file_->data(), file_->size(), header_, path_);
}

FaceStreamStats MappedPly::for_each_triangle_block(
    const std::function<void(uint64_t, const uint32_t*, std::size_t)>& fn, std::size_t block) const {
  FaceStreamStats st;
  if (!has_face_element_) return st;
  const PlyElement& e = header_.elements[face_element_];
  const char* d = file_->data();
  const std::size_t size = file_->size();
  std::size_t pos = face_begin_;
  std::vector<uint32_t> tris;
  tris.reserve(3 * block + 64);
  std::vector<int64_t> idx;
  uint64_t first = 0;
  auto need = [&](std::size_t bytes, uint64_t r) {
    if (pos + bytes > size || pos + bytes < pos)
      throw PlyError(path_, at_byte(size), "body ends inside face record " + std::to_string(r));
  };
  // The usual record (fixed scalars around one `list uchar int|uint` of 3 indices, native byte
  // order) is read directly; any other record takes the general path below. The per-record type
  // switches were a sixth of a partition's time at 27M faces.
  std::size_t before = 0, after = 0;
  bool direct = !swap_;
  for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
    const PlyProperty& p = e.properties[k];
    if (k == face_list_) {
      direct &= p.is_list && p.count_type == PlyScalar::uint8 && (p.type == PlyScalar::int32 || p.type == PlyScalar::uint32);
      continue;
    }
    if (p.is_list) direct = false;
    else (k < face_list_ ? before : after) += scalar_size(p.type);
  }
  const bool signed_indices = e.properties[face_list_].type == PlyScalar::int32;
  auto flush_full_block = [&] {
    if (tris.size() < 3 * block) return;
    fn(first, tris.data(), tris.size() / 3);
    first += tris.size() / 3;
    tris.clear();
    // The pages read so far go back (they stay in the page cache): the resident set of a pass
    // stays a few blocks whatever the file size. Vertex pages, read at random, go back too and
    // fault in again from the cache when needed: faces written cluster by cluster reach across
    // the whole vertex section, so even a few blocks would make it all resident.
    release_range(face_begin_, pos - face_begin_);
    release_range(vertex_begin_, nv_ * vertex_stride_);
  };
  for (uint64_t r = 0; r < e.count; ++r) {
    if (direct && pos + before + 13 + after <= size && static_cast<uint8_t>(d[pos + before]) == 3) {
      uint32_t t[3];
      std::memcpy(t, d + pos + before + 1, sizeof t);
      bool ok = true;
      for (uint32_t v : t) ok &= (!signed_indices || int32_t(v) >= 0) && v < nv_;
      if (ok) tris.insert(tris.end(), t, t + 3);
      else ++st.invalid_faces;
      pos += before + 13 + after;
      ++st.records;
      flush_full_block();
      continue;
    }
    for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
      const PlyProperty& p = e.properties[k];
      if (!p.is_list) {
        need(scalar_size(p.type), r);
        pos += scalar_size(p.type);
        continue;
      }
      need(scalar_size(p.count_type), r);
      const int64_t n = load_int(d + pos, p.count_type, swap_);
      if (n < 0) throw PlyError(path_, at_byte(pos), "face record " + std::to_string(r) + ": negative list length");
      pos += scalar_size(p.count_type);
      const std::size_t is = scalar_size(p.type);
      need(std::size_t(n) * is, r);
      if (k == face_list_) {
        idx.resize(std::size_t(n));
        bool ok = n >= 3;
        for (int64_t i = 0; i < n; ++i) {
          idx[i] = load_int(d + pos + std::size_t(i) * is, p.type, swap_);
          ok &= idx[i] >= 0 && uint64_t(idx[i]) < nv_;
        }
        if (n < 3) ++st.faces_too_short;
        else if (!ok) ++st.invalid_faces;
        else {
          if (n > 3) ++st.polygons_triangulated;
          for (int64_t i = 1; i + 1 < n; ++i) {
            tris.push_back(uint32_t(idx[0]));
            tris.push_back(uint32_t(idx[i]));
            tris.push_back(uint32_t(idx[i + 1]));
          }
        }
      }
      pos += std::size_t(n) * is;
    }
    ++st.records;
    flush_full_block();
  }
  if (!tris.empty()) fn(first, tris.data(), tris.size() / 3);
  st.triangles = first + tris.size() / 3;
  return st;
}

void MappedPly::for_each_face_attribute_block(const std::function<void(const uint8_t*, std::size_t)>& fn,
                                              std::size_t block) const {
  if (!has_face_element_ || face_attributes_.empty()) return;
  const PlyElement& e = header_.elements[face_element_];
  const char* d = file_->data();
  const std::size_t size = file_->size();
  const uint32_t stride = face_attributes_.stride;
  std::vector<std::size_t> offs(e.properties.size());
  std::vector<uint8_t> out, one(stride);
  out.reserve(std::size_t(stride) * (block + 256));
  std::size_t pos = face_begin_;
  auto need = [&](std::size_t bytes, uint64_t r) {
    if (pos + bytes > size || pos + bytes < pos)
      throw PlyError(path_, at_byte(size), "body ends inside face record " + std::to_string(r));
  };
  for (uint64_t r = 0; r < e.count; ++r) {
    uint64_t triangles = 0;
    for (int k = 0; k < static_cast<int>(e.properties.size()); ++k) {
      const PlyProperty& p = e.properties[k];
      offs[k] = pos;
      if (!p.is_list) {
        need(scalar_size(p.type), r);
        pos += scalar_size(p.type);
        continue;
      }
      need(scalar_size(p.count_type), r);
      const int64_t n = load_int(d + pos, p.count_type, swap_);
      if (n < 0) throw PlyError(path_, at_byte(pos), "face record " + std::to_string(r) + ": negative list length");
      pos += scalar_size(p.count_type);
      const std::size_t is = scalar_size(p.type);
      need(std::size_t(n) * is, r);
      if (k == face_list_ && n >= 3) {  // the triangles for_each_triangle_block makes of it
        bool ok = true;
        for (int64_t i = 0; i < n && ok; ++i) {
          const int64_t v = load_int(d + pos + std::size_t(i) * is, p.type, swap_);
          ok = v >= 0 && uint64_t(v) < nv_;
        }
        if (ok) triangles = uint64_t(n) - 2;
      }
      pos += std::size_t(n) * is;
    }
    if (!triangles) continue;
    uint8_t* to = one.data();
    for (const Field& f : face_kept_) {
      const std::size_t n = scalar_size(f.type);
      const char* from = d + offs[f.property];
      if (swap_)
        for (std::size_t k = 0; k < n; ++k) to[k] = static_cast<uint8_t>(from[n - 1 - k]);
      else
        std::memcpy(to, from, n);
      to += n;
    }
    for (uint64_t t = 0; t < triangles; ++t) out.insert(out.end(), one.begin(), one.end());
    if (out.size() >= std::size_t(stride) * block) {
      fn(out.data(), out.size() / stride);
      out.clear();
      release_range(face_begin_, pos - face_begin_);
    }
  }
  if (!out.empty()) fn(out.data(), out.size() / stride);
}

void MappedPly::release_range(std::size_t offset, std::size_t bytes) const {
  const uintptr_t page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  const uintptr_t a = reinterpret_cast<uintptr_t>(file_->data()) + offset;
  const uintptr_t lo = (a + page - 1) & ~(page - 1);  // whole pages inside the range only
  const uintptr_t hi = (a + bytes) & ~(page - 1);
  if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
}

void MappedPly::release_pages() const { release_range(0, file_->size()); }

}  // namespace gravifix
