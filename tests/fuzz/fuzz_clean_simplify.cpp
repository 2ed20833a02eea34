// clean, then simplify, on small meshes decoded from the fuzz bytes, so the fuzzer explores
// geometry (coplanar and crossing faces, folds, pinches, holes, duplicates) and not only parse
// errors. Two decodings, chosen by the first byte:
//   soup: up to 64 vertices on a small integer grid (exact coincidences and coplanarity are
//         common) and up to 300 faces of three vertex bytes each;
//   grid: a 7 x 7 grid of 72 faces, then edits of 4 bytes each: move a vertex, flip, drop or
//         duplicate a face, re-point a corner.
// The oracle: whatever clean says it achieved holds when checked again from scratch (the same
// diagnostics and the exact intersection search), and simplify keeps indices in range.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/self_intersections.hpp"
#include "simplify/qem_simplify.hpp"

namespace {

using gravifix::IndexedMesh;

struct Bytes {
  const uint8_t* p;
  std::size_t n, at = 0;
  bool more() const { return at < n; }
  uint8_t next() { return at < n ? p[at++] : 0; }
};

IndexedMesh soup(Bytes& b) {
  IndexedMesh m;
  const uint32_t nv = 3 + b.next() % 62;
  for (uint32_t v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) m.positions.push_back(double(int8_t(b.next()) % 8));
  while (b.more() && m.triangles.size() < 900)
    for (int k = 0; k < 3; ++k) m.triangles.push_back(b.next() % nv);
  m.triangles.resize(m.triangles.size() / 3 * 3);
  return m;
}

IndexedMesh grid(Bytes& b) {
  constexpr uint32_t n = 7;
  IndexedMesh m;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) m.positions.insert(m.positions.end(), {double(i), double(j), 0.0});
  for (uint32_t j = 0; j + 1 < n; ++j)
    for (uint32_t i = 0; i + 1 < n; ++i) {
      const uint32_t a = j * n + i, c = a + n;
      m.triangles.insert(m.triangles.end(), {a, a + 1, c + 1, a, c + 1, c});
    }
  while (b.more()) {
    const uint8_t op = b.next(), x = b.next(), y = b.next(), z = b.next();
    const std::size_t nf = m.triangles.size() / 3, nv = m.vertex_count();
    switch (op % 5) {
      case 0: {  // move a vertex (quarter-unit steps: exact ties with the grid stay possible)
        double* p = &m.positions[3 * (x % nv)];
        p[0] = 0.25 * double(int8_t(y) % 40), p[1] = 0.25 * double(int8_t(z) % 40), p[2] = 0.25 * double(int8_t(op) % 16);
        break;
      }
      case 1: if (nf) std::swap(m.triangles[3 * (x % nf) + 1], m.triangles[3 * (x % nf) + 2]); break;
      case 2: if (nf > 1) m.triangles.erase(m.triangles.begin() + 3 * (x % nf), m.triangles.begin() + 3 * (x % nf) + 3); break;
      case 3: if (nf && nf < 300) m.triangles.insert(m.triangles.end(), {m.triangles[3 * (x % nf)], m.triangles[3 * (x % nf) + 2], m.triangles[3 * (x % nf) + 1]}); break;
      case 4: if (nf) m.triangles[3 * (x % nf) + y % 3] = z % nv; break;
    }
  }
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Bytes b{data, size};
  const uint8_t mode = b.next();
  const IndexedMesh m = mode % 2 ? grid(b) : soup(b);
  if (m.triangles.empty()) return 0;
  gravifix::CleanOptions o;
  o.max_iterations = 4;
  const gravifix::CleanResult r = gravifix::clean_mesh(m, o);
  const std::size_t nv = r.mesh.vertex_count();
  for (uint32_t i : r.mesh.triangles)
    if (i >= nv) __builtin_trap();
  if (!r.log.success) return 0;
  const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(r.mesh);
  if (d.nonmanifold_edges || d.nonmanifold_vertices || d.degenerate_faces || d.duplicate_faces ||
      d.duplicate_vertices || d.inconsistent_edges || d.shells != 1)
    __builtin_trap();  // clean said clean, and it is not
  if (!gravifix::find_self_intersections(r.mesh).pairs.empty()) __builtin_trap();
  gravifix::SimplifyOptions so;
  so.targets = {std::max<uint64_t>(4, nv / 2), std::max<uint64_t>(3, nv / 4)};
  const gravifix::SimplifyResult s = gravifix::simplify_mesh(r.mesh, so);
  for (const gravifix::SimplifyLevel& l : s.levels) {
    const std::size_t lv = l.mesh.vertex_count();
    for (uint32_t i : l.mesh.triangles)
      if (i >= lv) __builtin_trap();
    for (uint32_t o2 : l.original_index)
      if (o2 >= nv) __builtin_trap();
  }
  return 0;
}
