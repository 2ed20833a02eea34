#include "mesh_exports.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace gravifix {

namespace {

// A buffered output file; a failed write throws (these are test and benchmark inputs).
class Out {
 public:
  explicit Out(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "wb")) {
    if (!f_) throw std::runtime_error(path + ": cannot create");
  }
  ~Out() {
    if (f_) std::fclose(f_);
  }
  void write(const void* p, std::size_t n) {
    if (buf_.size() + n > (1u << 20)) flush();
    buf_.insert(buf_.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n);
  }
  void text(const char* s) { write(s, std::strlen(s)); }
  void number(float v) {
    char b[32];
    const auto r = std::to_chars(b, b + sizeof b, v);
    write(b, std::size_t(r.ptr - b));
  }
  void integer(long long v) {
    char b[24];
    const auto r = std::to_chars(b, b + sizeof b, v);
    write(b, std::size_t(r.ptr - b));
  }
  void close() {
    flush();
    if (std::fclose(f_) != 0) throw std::runtime_error(path_ + ": write failed");
    f_ = nullptr;
  }

 private:
  void flush() {
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
      throw std::runtime_error(path_ + ": write failed");
    buf_.clear();
  }
  std::string path_;
  std::FILE* f_;
  std::vector<char> buf_;
};

void corners(const IndexedMesh& m, std::size_t f, float c[9], float n[3]) {
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) c[3 * k + a] = static_cast<float>(m.positions[3 * std::size_t(m.triangles[3 * f + k]) + a]);
  const float u[3] = {c[3] - c[0], c[4] - c[1], c[5] - c[2]}, v[3] = {c[6] - c[0], c[7] - c[1], c[8] - c[2]};
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  const float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (l > 0) n[0] /= l, n[1] /= l, n[2] /= l;
}

}  // namespace

void write_stl_binary(const std::string& path, const IndexedMesh& mesh) {
  Out out(path);
  char header[80] = "binary STL written by gravifix mesh_exports";
  out.write(header, sizeof header);
  const uint32_t n = static_cast<uint32_t>(mesh.face_count());
  out.write(&n, 4);
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    float c[9], nv[3];
    corners(mesh, f, c, nv);
    const uint16_t attr = 0;
    out.write(nv, sizeof nv);
    out.write(c, sizeof c);
    out.write(&attr, 2);
  }
  out.close();
}

void write_stl_ascii(const std::string& path, const IndexedMesh& mesh) {
  Out out(path);
  out.text("solid gravifix\n");
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    float c[9], nv[3];
    corners(mesh, f, c, nv);
    out.text("  facet normal ");
    for (int a = 0; a < 3; ++a) out.number(nv[a]), out.text(a < 2 ? " " : "\n");
    out.text("    outer loop\n");
    for (int k = 0; k < 3; ++k) {
      out.text("      vertex ");
      for (int a = 0; a < 3; ++a) out.number(c[3 * k + a]), out.text(a < 2 ? " " : "\n");
    }
    out.text("    endloop\n  endfacet\n");
  }
  out.text("endsolid gravifix\n");
  out.close();
}

void write_obj(const std::string& path, const IndexedMesh& mesh, const ObjExportOptions& options) {
  Out out(path);
  out.text("# OBJ written by gravifix mesh_exports\n");
  const bool colors = options.colors && mesh.has_colors();
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    out.text("v ");
    for (int a = 0; a < 3; ++a) out.number(static_cast<float>(mesh.positions[3 * v + a])), out.text(a < 2 || colors ? " " : "\n");
    if (colors)
      for (int a = 0; a < 3; ++a) out.number(mesh.colors[4 * v + a] / 255.0f), out.text(a < 2 ? " " : "\n");
  }
  const NormalFields nf = normal_fields(mesh.attributes);
  const bool normals = options.normals && nf.present();
  for (std::size_t v = 0; normals && v < mesh.vertex_count(); ++v) {
    out.text("vn ");
    for (int a = 0; a < 3; ++a)
      out.number(static_cast<float>(get_value(mesh.attributes, mesh.attributes.of(v), nf.axis[a]))), out.text(a < 2 ? " " : "\n");
  }
  const long long nv = static_cast<long long>(mesh.vertex_count());
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    out.text("f");
    for (int k = 0; k < 3; ++k) {
      out.text(" ");
      const long long i = mesh.triangles[3 * f + k];
      out.integer(options.relative_indices ? i - nv : i + 1);
      if (normals) out.text("//"), out.integer(options.relative_indices ? i - nv : i + 1);
    }
    out.text("\n");
  }
  out.close();
}

}  // namespace gravifix
