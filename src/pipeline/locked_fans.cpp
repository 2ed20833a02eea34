#include "locked_fans.hpp"

#include "mesh/diagnose.hpp"
#include "mesh/vertex_fans.hpp"

namespace gravifix {

std::optional<std::vector<uint32_t>> split_locked_fans(IndexedMesh& m, std::vector<uint8_t>& locked) {
  const std::size_t nv = m.vertex_count(), nf = m.face_count();
  uint32_t* T = m.triangles.data();
  auto usable = [&](std::size_t f) { return T[3 * f] != T[3 * f + 1] && T[3 * f + 1] != T[3 * f + 2] && T[3 * f] != T[3 * f + 2]; };
  // Sorted by (vertex, fan root, corner): a vertex's first fan keeps it.
  const std::vector<FanCorner> fans = vertex_fans(T, nf, nv, usable, [](uint32_t) { return true; });
  for (const FanCorner& c : fans)
    if (!locked[c.v]) return std::nullopt;
  std::vector<uint32_t> source;
  uint32_t to = 0;
  for (std::size_t i = 0; i < fans.size(); ++i) {
    const FanCorner& c = fans[i];
    const bool new_vertex = i == 0 || fans[i - 1].v != c.v;
    if (new_vertex) {
      to = c.v;
    } else if (fans[i - 1].root != c.root) {
      to = static_cast<uint32_t>(nv + source.size());
      source.push_back(c.v);
    }
    T[c.c] = to;
  }
  for (uint32_t v : source) {  // copied out first: an insert from the vector itself may reallocate it
    const std::vector<double> p(&m.positions[3 * std::size_t(v)], &m.positions[3 * std::size_t(v)] + 3);
    m.positions.insert(m.positions.end(), p.begin(), p.end());
    if (m.has_colors()) {
      const std::vector<uint8_t> rgba(&m.colors[4 * std::size_t(v)], &m.colors[4 * std::size_t(v)] + 4);
      m.colors.insert(m.colors.end(), rgba.begin(), rgba.end());
    }
    if (!m.quality.empty()) m.quality.push_back(float(m.quality[v]));
    if (!m.attributes.bytes.empty()) {
      const std::vector<uint8_t> a(m.attributes.of(v), m.attributes.of(v) + m.attributes.stride);
      m.attributes.bytes.insert(m.attributes.bytes.end(), a.begin(), a.end());
    }
    locked.push_back(1);
  }
  return source;
}

std::optional<std::vector<uint32_t>> manifold_with_locked_copies(IndexedMesh& m, std::vector<uint8_t>& locked) {
  if (!has_oriented_manifold_edges(m)) return std::nullopt;
  return split_locked_fans(m, locked);
}

}  // namespace gravifix
