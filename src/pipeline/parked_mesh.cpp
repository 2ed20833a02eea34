#include "parked_mesh.hpp"

#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <memory>

#include "stream/ply_header.hpp"

#include "core/errors.hpp"

namespace gravifix {

namespace {

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

template <class T>
void put(std::FILE* f, const std::vector<T>& a, const std::string& path) {
  const uint64_t n = a.size();
  if (std::fwrite(&n, sizeof n, 1, f) != 1 || (n && std::fwrite(a.data(), sizeof(T), n, f) != n))
    throw IoError(path + ": cannot write the parked mesh");
}

template <class T>
void get(std::FILE* f, std::vector<T>& a, const std::string& path) {
  uint64_t n = 0;
  if (std::fread(&n, sizeof n, 1, f) != 1) throw IoError(path + ": parked mesh is short");
  a.resize(n);
  if (n && std::fread(a.data(), sizeof(T), n, f) != n) throw IoError(path + ": parked mesh is short");
}

// A block's layout as "name type" lines, then its bytes.
void put_block(std::FILE* f, const PropertyBlock& b, const std::string& path) {
  std::string layout;
  for (const auto& p : b.properties) layout += p.name + " " + std::string(to_string(p.type)) + "\n";
  put(f, std::vector<char>(layout.begin(), layout.end()), path);
  put(f, b.bytes, path);
}

void get_block(std::FILE* f, PropertyBlock& b, const std::string& path) {
  std::vector<char> text;
  get(f, text, path);
  b = PropertyBlock();
  std::size_t at = 0;
  const std::string layout(text.begin(), text.end());
  while (at < layout.size()) {
    const std::size_t space = layout.find(' ', at), end = layout.find('\n', at);
    if (space == std::string::npos || end == std::string::npos || space > end) throw IoError(path + ": parked mesh is damaged");
    const auto type = parse_scalar(std::string_view(layout).substr(space + 1, end - space - 1));
    if (!type) throw IoError(path + ": parked mesh is damaged");
    b.add(layout.substr(at, space - at), *type);
    at = end + 1;
  }
  get(f, b.bytes, path);
}

}  // namespace

void park_mesh(IndexedMesh& mesh, const std::string& path) {
  {
    File f(std::fopen(path.c_str(), "wb"), &std::fclose);
    if (!f) throw IoError(path + ": cannot create the parked mesh");
    put(f.get(), mesh.positions, path);
    put(f.get(), mesh.colors, path);
    put(f.get(), mesh.quality, path);
    put(f.get(), mesh.triangles, path);
    put(f.get(), mesh.face_flags, path);
    const std::vector<uint8_t> dp = {uint8_t(mesh.double_precision)};
    put(f.get(), dp, path);
    put_block(f.get(), mesh.attributes, path);
    put_block(f.get(), mesh.face_attributes, path);
    if (std::fflush(f.get()) != 0) throw IoError(path + ": cannot write the parked mesh");
  }
  mesh = IndexedMesh();
}

IndexedMesh unpark_mesh(const std::string& path) {
  IndexedMesh m;
  {
    File f(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!f) throw IoError(path + ": cannot open the parked mesh");
    get(f.get(), m.positions, path);
    get(f.get(), m.colors, path);
    get(f.get(), m.quality, path);
    get(f.get(), m.triangles, path);
    get(f.get(), m.face_flags, path);
    std::vector<uint8_t> dp;
    get(f.get(), dp, path);
    m.double_precision = !dp.empty() && dp[0];
    get_block(f.get(), m.attributes, path);
    get_block(f.get(), m.face_attributes, path);
  }
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return m;
}

}  // namespace gravifix
