#include "mesh_formats.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstring>

#include "mapped_file.hpp"
#include "spill_writer.hpp"

namespace gravifix {

namespace detail {
ConvertStats convert_stl(const MappedFile& f, const std::string& path, const std::string& ply_path);
ConvertStats convert_obj(const MappedFile& f, const std::string& path, const std::string& ply_path,
                         const ConvertOptions& options);
}  // namespace detail

namespace {

std::string lower_extension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

PlyHeader header_with_counts(uint64_t vertices, uint64_t faces, MeshFormat f) {
  PlyHeader h;
  h.format = PlyFormat::binary_little_endian;
  h.comments.push_back(std::string("declared counts of an ") + to_string(f) + " file (not converted)");
  PlyElement v{"vertex", vertices, {}};
  for (const char* c : {"x", "y", "z"}) v.properties.push_back(PlyProperty{c, false, PlyScalar::float32, PlyScalar::uint8});
  PlyElement fe{"face", faces, {PlyProperty{"vertex_indices", true, PlyScalar::int32, PlyScalar::uint8}}};
  h.elements = {v, fe};
  return h;
}

// Lines whose first word is `vertex_key` and `face_key`, counted in one pass at memory speed.
std::pair<uint64_t, uint64_t> count_lines(const MappedFile& f, std::string_view vertex_key, std::string_view face_key) {
  uint64_t nv = 0, nf = 0;
  const char* p = f.data();
  const char* end = p + f.size();
  spill::PageReleaser pages(p);
  auto word_is = [&](const char* at, std::string_view w) {
    return std::size_t(end - at) > w.size() && std::memcmp(at, w.data(), w.size()) == 0 &&
           (spill::is_space(at[w.size()]) || at[w.size()] == '\n');
  };
  while (p < end) {
    while (p < end && spill::is_space(*p)) ++p;
    if (p < end) {
      nv += word_is(p, vertex_key);
      nf += word_is(p, face_key);
    }
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p)));
    p = nl ? nl + 1 : end;
    pages.read_up_to(p);
  }
  return {nv, nf};
}

}  // namespace

MeshFormat mesh_format_of(const std::string& path) {
  const std::string e = lower_extension(path);
  if (e == ".stl") return MeshFormat::stl;
  if (e == ".obj") return MeshFormat::obj;
  return MeshFormat::ply;
}

const char* to_string(MeshFormat f) {
  switch (f) {
    case MeshFormat::stl: return "STL";
    case MeshFormat::obj: return "OBJ";
    default: return "PLY";
  }
}

bool is_mesh_file_name(const std::filesystem::path& p) {
  const std::string e = lower_extension(p);
  return e == ".ply" || e == ".stl" || e == ".obj";
}

ConvertStats convert_to_ply(const std::string& path, MeshFormat format, const std::string& ply_path,
                            const ConvertOptions& options) {
  const MappedFile f(path);
  // Read front to back once; not MappedFile::advise_sequential, which maps the whole file in at
  // once: the converters hand pages back behind them (spill::PageReleaser) instead.
  if (f.size()) ::madvise(const_cast<char*>(f.data()), f.size(), MADV_SEQUENTIAL);
  return read_checked(f, [&] {
    return format == MeshFormat::stl ? detail::convert_stl(f, path, ply_path)
                                     : detail::convert_obj(f, path, ply_path, options);
  });
}

PlyHeader declared_header(const std::string& path, MeshFormat format) {
  const MappedFile f(path);
  return read_checked(f, [&] {
    if (format == MeshFormat::obj) {
      const auto [nv, nf] = count_lines(f, "v", "f");
      return header_with_counts(nv, nf, format);
    }
    uint32_t n = 0;
    if (f.size() >= 84) std::memcpy(&n, f.data() + 80, 4);
    if (f.size() >= 84 && 84 + 50 * uint64_t(n) == f.size()) return header_with_counts(3 * uint64_t(n), n, format);
    const auto [nv, nf] = count_lines(f, "vertex", "facet");
    return header_with_counts(nv, nf, format);
  });
}

}  // namespace gravifix
