// verify_mesh_file with faces proved in advance (`run`'s stage 6, docs/run.md): pairs of two proven
// faces are not searched, pairs with an open face are, and the proof is taken only when the file's
// proven faces give its count and geometry checksum.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "pipeline/verify_output.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "test_meshes.hpp"
#include "test_util.hpp"

namespace {

// A flat 40 x 40 grid over the unit square and, last, a thin triangle piercing it near the centre.
gravifix::IndexedMesh pierced_grid() {
  gravifix::IndexedMesh m;
  m.double_precision = true;
  gftest::append_flat_grid(m, 0.0, 0.025, 40, 40);
  const auto a = static_cast<uint32_t>(m.vertex_count());
  m.positions.insert(m.positions.end(), {0.4901, 0.5003, 0.02, 0.4902, 0.5302, 0.02, 0.5251, 0.5151, -0.05});
  m.triangles.insert(m.triangles.end(), {a, a + 1, a + 2});
  return m;
}

// Every face of the file at `path` for which `take(f)` holds, marked proven, with its checksum.
template <class Take>
gravifix::ProvenFaces prove(const std::string& path, Take take) {
  const gravifix::IndexedMesh m = gravifix::read_ply(path).mesh;
  gravifix::ProvenFaces p;
  const double* P = m.positions.data();
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    if (!take(f)) continue;
    p.set(f);
    ++p.count;
    const uint32_t* t = &m.triangles[3 * f];
    p.hash += gravifix::face_geometry_hash(&P[3 * std::size_t(t[0])], &P[3 * std::size_t(t[1])], &P[3 * std::size_t(t[2])]);
  }
  return p;
}

}  // namespace

TEST_CASE("verify_mesh_file: proven faces are searched only against open ones, and only if the file matches the proof",
          "[run]") {
  gftest::TempDir tmp;
  const std::string path = tmp.file("pierced.ply");
  const gravifix::IndexedMesh m = pierced_grid();
  gravifix::write_ply(path, m);
  const std::size_t spike = m.face_count() - 1;
  const gravifix::OutputCheck full = gravifix::verify_mesh_file(path, 4, tmp.path().string(), {});
  REQUIRE(full.clusters >= 2);
  REQUIRE(full.intersecting_pairs > 0);  // the spike against the grid faces it crosses
  CHECK(full.proven_faces == 0);
  auto same_diagnosis = [&](const gravifix::OutputCheck& c) {
    CHECK(c.diagnosis.faces == full.diagnosis.faces);
    CHECK(c.diagnosis.boundary_edges == full.diagnosis.boundary_edges);
    CHECK(c.diagnosis.boundary_loops == full.diagnosis.boundary_loops);
    CHECK(c.diagnosis.nonmanifold_vertices == full.diagnosis.nonmanifold_vertices);
    CHECK(c.diagnosis.shells == full.diagnosis.shells);
  };

  SECTION("the grid proven, the spike open: every pair is still found") {
    const gravifix::ProvenFaces p = prove(path, [&](std::size_t f) { return f != spike; });
    const gravifix::OutputCheck c = gravifix::verify_mesh_file(path, 4, tmp.path().string(), {}, &p);
    CHECK(c.proof_matched);
    CHECK(c.proven_faces == spike);
    CHECK(c.intersecting_pairs == full.intersecting_pairs);
    same_diagnosis(c);
  }
  SECTION("every face proven: the proof is the caller's, and their pairs are not searched") {
    const gravifix::ProvenFaces p = prove(path, [](std::size_t) { return true; });
    const gravifix::OutputCheck c = gravifix::verify_mesh_file(path, 4, tmp.path().string(), {}, &p);
    CHECK(c.proof_matched);
    CHECK(c.intersecting_pairs == 0);
    same_diagnosis(c);
  }
  SECTION("a checksum the file does not give (a corner moved since the proof): every pair is searched") {
    gravifix::ProvenFaces p = prove(path, [](std::size_t) { return true; });
    p.hash += 1;
    const gravifix::OutputCheck c = gravifix::verify_mesh_file(path, 4, tmp.path().string(), {}, &p);
    CHECK_FALSE(c.proof_matched);
    CHECK(c.proven_faces == 0);
    CHECK(c.intersecting_pairs == full.intersecting_pairs);
    same_diagnosis(c);
  }
  SECTION("the spike moved after the proof: the file's checksum differs, and its pairs are found") {
    const gravifix::ProvenFaces p = prove(path, [](std::size_t) { return true; });
    gravifix::IndexedMesh moved = m;
    moved.positions[moved.positions.size() - 1] = -0.06;
    gravifix::write_ply(path, moved);
    const gravifix::OutputCheck c = gravifix::verify_mesh_file(path, 4, tmp.path().string(), {}, &p);
    CHECK_FALSE(c.proof_matched);
    CHECK(c.intersecting_pairs > 0);
  }
  SECTION("a proven face the file does not have: every pair is searched") {
    gravifix::ProvenFaces p = prove(path, [](std::size_t) { return true; });
    ++p.count;
    const gravifix::OutputCheck c = gravifix::verify_mesh_file(path, 4, tmp.path().string(), {}, &p);
    CHECK_FALSE(c.proof_matched);
    CHECK(c.intersecting_pairs == full.intersecting_pairs);
  }
}
