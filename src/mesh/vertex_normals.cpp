#include "vertex_normals.hpp"

#include <algorithm>
#include <cmath>

namespace gravifix {

void recompute_normals(IndexedMesh& m, const std::vector<uint8_t>* which) {
  PropertyBlock& a = m.attributes;
  const NormalFields nf = normal_fields(a);
  if (!nf.present() || a.bytes.size() != m.vertex_count() * a.stride) return;
  const std::size_t nv = m.vertex_count();
  auto wanted = [&](uint32_t v) { return !which || (*which)[v]; };
  std::vector<double> sum;
  std::vector<uint32_t> slot(nv, UINT32_MAX);  // only the wanted vertices get a sum
  uint32_t n = 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (wanted(uint32_t(v))) slot[v] = n++;
  if (n == 0) return;
  sum.assign(3 * std::size_t(n), 0.0);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    if (slot[t[0]] == UINT32_MAX && slot[t[1]] == UINT32_MAX && slot[t[2]] == UINT32_MAX) continue;
    const double *p = &m.positions[3 * std::size_t(t[0])], *q = &m.positions[3 * std::size_t(t[1])],
                 *r = &m.positions[3 * std::size_t(t[2])];
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, w[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    if (!std::isfinite(c[0] + c[1] + c[2])) continue;
    for (int k = 0; k < 3; ++k)
      if (slot[t[k]] != UINT32_MAX)
        for (int d = 0; d < 3; ++d) sum[3 * std::size_t(slot[t[k]]) + d] += c[d];
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (slot[v] == UINT32_MAX) continue;
    const double* s = &sum[3 * std::size_t(slot[v])];
    const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (!(len > 0) || !std::isfinite(len)) continue;
    for (int d = 0; d < 3; ++d) set_value(a, a.of(v), nf.axis[d], s[d] / len);
  }
}

void add_normal_attributes(IndexedMesh& m) {
  if (normal_fields(m.attributes).present()) return;
  const std::size_t nv = m.vertex_count();
  PropertyBlock b = m.attributes.layout();
  for (const char* name : {"nx", "ny", "nz"})
    if (b.find(name) < 0) b.add(name, PlyScalar::float32);
  if (!normal_fields(b).present()) return;  // an integer nx: left as it is
  b.bytes.assign(nv * b.stride, 0);
  for (std::size_t v = 0; v < nv && m.attributes.stride; ++v)
    std::copy_n(m.attributes.of(v), m.attributes.stride, b.of(v));
  m.attributes = std::move(b);
}

}  // namespace gravifix
