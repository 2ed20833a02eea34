#include "mesh_marks.hpp"

#include <tbb/parallel_sort.h>

#include <algorithm>

#include "../mesh/edge_map.hpp"
#include "../mesh/exact_predicates.hpp"
#include "../mesh/self_intersections.hpp"

namespace gravifix::report {
namespace {

struct EdgeFace {
  uint64_t key;
  uint32_t face;
  bool operator<(const EdgeFace& o) const { return key < o.key || (key == o.key && face < o.face); }
};

bool valid_face(const IndexedMesh& m, std::size_t f) {
  const uint32_t* t = &m.triangles[3 * f];
  return t[0] < m.vertex_count() && t[1] < m.vertex_count() && t[2] < m.vertex_count();
}

// Every edge of every valid face without a repeated index, sorted by edge then face.
std::vector<EdgeFace> sorted_edges(const IndexedMesh& m) {
  std::vector<EdgeFace> e;
  e.reserve(m.triangles.size());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    if (!valid_face(m, f) || has_repeated_index(t)) continue;
    for (int k = 0; k < 3; ++k) e.push_back({edge_key(t[k], t[(k + 1) % 3]), uint32_t(f)});
  }
  tbb::parallel_sort(e.begin(), e.end());
  return e;
}

}  // namespace

DefectFaces find_defect_faces(const IndexedMesh& m) {
  DefectFaces d;
  d.face_class.assign(m.face_count(), kNoDefect);
  auto mark = [&](std::size_t f, DefectClass c) { d.face_class[f] = std::max<uint8_t>(d.face_class[f], c); };
  const std::vector<EdgeFace> e = sorted_edges(m);
  std::vector<uint8_t> nm(m.face_count(), 0);
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j].key == e[i].key) ++j;
    if (j - i > 2)
      for (std::size_t k = i; k < j; ++k) nm[e[k].face] = 1;
    i = j;
  }
  for (std::size_t f = 0; f < nm.size(); ++f)
    if (nm[f]) ++d.nonmanifold, mark(f, kNonManifold);
  std::vector<uint8_t> si(m.face_count(), 0);
  for (const auto& [a, b] : find_self_intersections(m).pairs) si[a] = si[b] = 1;
  for (std::size_t f = 0; f < si.size(); ++f)
    if (si[f]) ++d.intersecting, mark(f, kIntersecting);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    if (!valid_face(m, f)) continue;
    const uint32_t* t = &m.triangles[3 * f];
    if (has_repeated_index(t) || exact::collinear3d(&m.positions[3 * std::size_t(t[0])], &m.positions[3 * std::size_t(t[1])],
                                             &m.positions[3 * std::size_t(t[2])]))
      ++d.degenerate, mark(f, kDegenerate);
  }
  return d;
}

std::vector<std::pair<uint32_t, uint32_t>> class_edges(const IndexedMesh& m, const std::vector<uint8_t>& face_class,
                                                       uint8_t cls) {
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (std::size_t f = 0; f < face_class.size(); ++f) {
    if (face_class[f] != cls || !valid_face(m, f)) continue;
    const uint32_t* t = &m.triangles[3 * f];
    for (int k = 0; k < 3; ++k) out.emplace_back(t[k], t[(k + 1) % 3]);
  }
  return out;
}

std::vector<std::pair<uint32_t, uint32_t>> boundary_edges(const IndexedMesh& m) {
  const std::vector<EdgeFace> e = sorted_edges(m);
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j].key == e[i].key) ++j;
    if (j - i == 1) out.emplace_back(uint32_t(e[i].key >> 32), uint32_t(e[i].key & 0xffffffffu));
    i = j;
  }
  return out;
}

}  // namespace gravifix::report
