#include "seam_locks.hpp"

#include <algorithm>
#include <cmath>

namespace gravifix {

std::vector<uint8_t> seam_vertices(const IndexedMesh& m) {
  const PropertyBlock& a = m.attributes;
  int u = a.find("texture_u"), v = a.find("texture_v");
  if (u < 0 || v < 0) u = a.find("s"), v = a.find("t");
  if (u < 0 || v < 0) return {};
  const std::size_t nv = m.vertex_count();
  const double* P = m.positions.data();
  std::vector<uint32_t> order;
  for (uint32_t i = 0; i < nv; ++i)
    if (std::isfinite(P[3 * i]) && std::isfinite(P[3 * i + 1]) && std::isfinite(P[3 * i + 2])) order.push_back(i);
  auto less = [&](uint32_t x, uint32_t y) {
    return std::lexicographical_compare(P + 3 * x, P + 3 * x + 3, P + 3 * y, P + 3 * y + 3);
  };
  std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return less(x, y) || (!less(y, x) && x < y); });
  auto same_uv = [&](uint32_t x, uint32_t y) {
    return get_value(a, a.of(x), u) == get_value(a, a.of(y), u) && get_value(a, a.of(x), v) == get_value(a, a.of(y), v);
  };
  std::vector<uint8_t> seam;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i + 1;
    while (j < order.size() && !less(order[i], order[j])) ++j;  // equal positions: [i, j)
    bool split = false;
    for (std::size_t k = i + 1; k < j && !split; ++k) split = !same_uv(order[i], order[k]);
    if (split) {
      if (seam.empty()) seam.assign(nv, 0);
      for (std::size_t k = i; k < j; ++k) seam[order[k]] = 1;
    }
    i = j;
  }
  return seam;
}

std::unique_ptr<IndexedMesh> seams_joined(const IndexedMesh& m, const std::vector<uint8_t>& seam) {
  if (seam.empty()) return nullptr;
  const double* P = m.positions.data();
  std::vector<uint32_t> copies;
  for (uint32_t v = 0; v < seam.size(); ++v)
    if (seam[v]) copies.push_back(v);
  auto less = [&](uint32_t x, uint32_t y) {
    return std::lexicographical_compare(P + 3 * x, P + 3 * x + 3, P + 3 * y, P + 3 * y + 3);
  };
  std::stable_sort(copies.begin(), copies.end(), less);  // ascending index within a position
  std::vector<uint32_t> to(m.vertex_count());
  for (uint32_t v = 0; v < to.size(); ++v) to[v] = v;
  for (std::size_t i = 0; i < copies.size();) {
    std::size_t j = i + 1;
    while (j < copies.size() && !less(copies[i], copies[j])) to[copies[j++]] = copies[i];
    i = j;
  }
  auto out = std::make_unique<IndexedMesh>();
  out->positions = m.positions;
  out->double_precision = m.double_precision;
  out->triangles.reserve(m.triangles.size());
  for (uint32_t v : m.triangles) out->triangles.push_back(to[v]);
  return out;
}

}  // namespace gravifix
