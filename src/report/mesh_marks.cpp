#include "mesh_marks.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "../mesh/edge_map.hpp"
#include "../mesh/exact_predicates.hpp"
#include "../mesh/self_intersections.hpp"

namespace gravifix::report {
namespace {

bool valid_face(const IndexedMesh& m, std::size_t f) {
  const uint32_t* t = &m.triangles[3 * f];
  return t[0] < m.vertex_count() && t[1] < m.vertex_count() && t[2] < m.vertex_count();
}

// The faces around each vertex (valid faces without a repeated index), in face order: those of v
// are face[start[v] .. start[v + 1]). 4 bytes per corner, a third of a sorted edge list's.
struct VertexFaces {
  std::vector<uint32_t> start, face;
};

VertexFaces vertex_faces(const IndexedMesh& m) {
  VertexFaces vf;
  vf.start.assign(m.vertex_count() + 1, 0);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    if (!valid_face(m, f) || has_repeated_index(t)) continue;
    for (int k = 0; k < 3; ++k) ++vf.start[t[k] + 1];
  }
  for (std::size_t v = 0; v < m.vertex_count(); ++v) vf.start[v + 1] += vf.start[v];
  vf.face.resize(vf.start.back());
  std::vector<uint32_t> fill(vf.start.begin(), vf.start.end() - 1);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    if (!valid_face(m, f) || has_repeated_index(t)) continue;
    for (int k = 0; k < 3; ++k) vf.face[fill[t[k]]++] = uint32_t(f);
  }
  return vf;
}

// How many faces have the edge {a, b}: those around a that also use b.
uint32_t edge_faces(const IndexedMesh& m, const VertexFaces& vf, uint32_t a, uint32_t b) {
  uint32_t n = 0;
  for (uint32_t i = vf.start[a]; i < vf.start[std::size_t(a) + 1]; ++i) {
    const uint32_t* t = &m.triangles[3 * std::size_t(vf.face[i])];
    n += t[0] == b || t[1] == b || t[2] == b;
  }
  return n;
}

// Per face, bit k set when its edge k (corner k to corner k+1) has `pick` faces.
template <class Pick>
std::vector<uint8_t> edge_bits(const IndexedMesh& m, const VertexFaces& vf, Pick&& pick) {
  std::vector<uint8_t> bits(m.face_count(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m.face_count(), 1 << 12), [&](const auto& r) {
    for (std::size_t f = r.begin(); f < r.end(); ++f) {
      const uint32_t* t = &m.triangles[3 * f];
      if (!valid_face(m, f) || has_repeated_index(t)) continue;
      for (int k = 0; k < 3; ++k)
        if (pick(edge_faces(m, vf, t[k], t[(k + 1) % 3]))) bits[f] |= uint8_t(1 << k);
    }
  });
  return bits;
}

}  // namespace

DefectFaces find_defect_faces(const IndexedMesh& m) {
  DefectFaces d;
  d.face_class.assign(m.face_count(), kNoDefect);
  auto mark = [&](std::size_t f, DefectClass c) { d.face_class[f] = std::max<uint8_t>(d.face_class[f], c); };
  {
    const VertexFaces vf = vertex_faces(m);
    const std::vector<uint8_t> nm = edge_bits(m, vf, [](uint32_t faces) { return faces > 2; });
    for (std::size_t f = 0; f < nm.size(); ++f)
      if (nm[f]) ++d.nonmanifold, mark(f, kNonManifold);
  }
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
  const std::vector<uint8_t> bits = edge_bits(m, vertex_faces(m), [](uint32_t faces) { return faces == 1; });
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (std::size_t f = 0; f < bits.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (bits[f] & (1 << k)) out.emplace_back(m.triangles[3 * f + std::size_t(k)], m.triangles[3 * f + std::size_t((k + 1) % 3)]);
  return out;
}

}  // namespace gravifix::report
