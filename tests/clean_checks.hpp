#pragma once
// The clean guarantees, re-decided with the in-core diagnostics (not read from any log), shared by
// the clean and run tests.
#include <catch2/catch.hpp>

#include <algorithm>

#include "mesh/diagnose.hpp"
#include "mesh/self_intersections.hpp"
#include "core/indexed_mesh.hpp"

namespace gftest {

/// The output is one clean shell, re-decided here (not read from the log).
inline void check_independently_clean(const gravifix::IndexedMesh& m) {
  REQUIRE(m.face_count() > 0);
  REQUIRE(std::all_of(m.triangles.begin(), m.triangles.end(), [&](uint32_t x) { return x < m.vertex_count(); }));
  const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(m);
  CHECK(d.nonmanifold_edges == 0);
  CHECK(d.nonmanifold_vertices == 0);
  CHECK(d.degenerate_faces == 0);
  CHECK(d.duplicate_vertices == 0);
  CHECK(d.duplicate_faces == 0);
  CHECK(d.inconsistent_edges == 0);
  CHECK(d.invalid_vertices == 0);
  CHECK(d.unreferenced_vertices == 0);
  CHECK(d.shells == 1);
  CHECK(gravifix::find_self_intersections(m).pairs.empty());
  CHECK(m.face_flags.size() == m.face_count());
}

}  // namespace gftest
