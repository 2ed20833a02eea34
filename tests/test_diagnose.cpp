// Tests for src/mesh/diagnose: every count of MeshDiagnosis on tiny meshes whose answer is worked
// out by hand in the comments (files in tests/data, read with gravifix::read_ply, plus a few meshes
// built in code). Self-intersections are a separate module and are not tested here.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/diagnose.hpp"
#include "stream/ply_reader.hpp"
#include "test_util.hpp"

using gravifix::diagnose_mesh;
using gravifix::IndexedMesh;
using gravifix::MeshDiagnosis;

namespace {

constexpr int64_t skip = -1;  // "not checked"

/// Expected counts; fields left at `skip` are not checked.
struct Expect {
  int64_t vertices = skip, faces = skip, shells = skip, boundary_edges = skip, boundary_loops = skip,
          nonmanifold_edges = skip, nonmanifold_vertices = skip, inconsistent_edges = skip,
          degenerate_faces = skip, repeated_index_faces = skip, duplicate_vertices = skip,
          duplicate_faces = skip, unreferenced_vertices = skip, invalid_vertices = skip;
  int64_t euler = INT64_MIN;  // may legitimately be negative
  double area = -1, bbox_diagonal = -1;
};

void check(const MeshDiagnosis& d, const Expect& e) {
#define GF_CHECK_COUNT(field) \
  if (e.field != skip) CHECK(static_cast<int64_t>(d.field) == e.field)
  GF_CHECK_COUNT(vertices);
  GF_CHECK_COUNT(faces);
  GF_CHECK_COUNT(shells);
  GF_CHECK_COUNT(boundary_edges);
  GF_CHECK_COUNT(boundary_loops);
  GF_CHECK_COUNT(nonmanifold_edges);
  GF_CHECK_COUNT(nonmanifold_vertices);
  GF_CHECK_COUNT(inconsistent_edges);
  GF_CHECK_COUNT(degenerate_faces);
  GF_CHECK_COUNT(repeated_index_faces);
  GF_CHECK_COUNT(duplicate_vertices);
  GF_CHECK_COUNT(duplicate_faces);
  GF_CHECK_COUNT(unreferenced_vertices);
  GF_CHECK_COUNT(invalid_vertices);
#undef GF_CHECK_COUNT
  if (e.euler != INT64_MIN) CHECK(d.euler_characteristic == e.euler);
  if (e.area >= 0) CHECK(d.area == Approx(e.area));
  if (e.bbox_diagonal >= 0) CHECK(d.bbox_diagonal == Approx(e.bbox_diagonal));
}

/// A clean, manifold, consistently oriented mesh has zero of every defect.
Expect clean() {
  Expect e;
  e.nonmanifold_edges = e.nonmanifold_vertices = e.inconsistent_edges = 0;
  e.degenerate_faces = e.repeated_index_faces = e.duplicate_vertices = e.duplicate_faces = 0;
  e.unreferenced_vertices = e.invalid_vertices = 0;
  return e;
}

MeshDiagnosis diagnose_file(const std::string& name) {
  gravifix::PlyData data = gravifix::read_ply(gftest::data_file(name));
  return diagnose_mesh(data.mesh);
}

const double sqrt3 = std::sqrt(3.0);

// Unit tetrahedron 0 (0,0,0) 1 (1,0,0) 2 (0,1,0) 3 (0,0,1), outward winding, offset by (dx, 0, 0).
void add_tetrahedron(IndexedMesh& m, double dx) {
  const uint32_t b = static_cast<uint32_t>(m.vertex_count());
  m.positions.insert(m.positions.end(), {dx, 0, 0, dx + 1, 0, 0, dx, 1, 0, dx, 0, 1});
  m.triangles.insert(m.triangles.end(), {b, b + 2, b + 1, b, b + 1, b + 3, b, b + 3, b + 2, b + 1, b + 2, b + 3});
}

}  // namespace

TEST_CASE("diagnose: closed tetrahedron", "[diagnose]") {
  // V 4, E 6, F 4: euler 2; every edge on exactly 2 faces, in opposite directions.
  Expect e = clean();
  e.vertices = 4;
  e.faces = 4;
  e.shells = 1;
  e.boundary_edges = 0;
  e.boundary_loops = 0;
  e.euler = 2;
  e.area = 1.5 + sqrt3 / 2;  // three right triangles of 1/2 and an equilateral one of side sqrt 2
  e.bbox_diagonal = sqrt3;
  check(diagnose_file("tetrahedron.ply"), e);
}

TEST_CASE("diagnose: cube missing one face", "[diagnose]") {
  // 12-triangle unit cube without the 2 top triangles: the top square's 4 edges are boundary and
  // form 1 loop; its diagonal is gone, so E = 12 + 5 = 17 and euler = 8 - 17 + 10 = 1.
  Expect e = clean();
  e.vertices = 8;
  e.faces = 10;
  e.shells = 1;
  e.boundary_edges = 4;
  e.boundary_loops = 1;
  e.euler = 1;
  e.area = 5;
  e.bbox_diagonal = sqrt3;
  check(diagnose_file("cube_open.ply"), e);
}

TEST_CASE("diagnose: three triangles on one edge", "[diagnose]") {
  // Edge 0-1 is used by 3 faces: 1 non-manifold edge. The 6 other edges are boundary, all touching
  // vertex 0 or 1, so they form 1 connected group. Around vertex 0 (and 1) the three faces all share
  // the edge 0-1, so they form one edge-connected fan: no non-manifold vertex. The 3-face edge is
  // not a two-face edge, so it is not counted as inconsistent. V 5, E 7, F 3: euler 1.
  Expect e;
  e.vertices = 5;
  e.faces = 3;
  e.shells = 1;
  e.boundary_edges = 6;
  e.boundary_loops = 1;
  e.nonmanifold_edges = 1;
  e.nonmanifold_vertices = 0;
  e.inconsistent_edges = 0;
  e.degenerate_faces = 0;
  e.duplicate_faces = 0;
  e.unreferenced_vertices = 0;
  e.euler = 1;
  e.area = 1.5;
  e.bbox_diagonal = std::sqrt(6.0);  // [0,1] x [-1,1] x [0,1]
  check(diagnose_file("nonmanifold_edge.ply"), e);
}

TEST_CASE("diagnose: bow-tie", "[diagnose]") {
  // Two triangles meeting only at vertex 0: its faces form 2 fans, so 1 non-manifold vertex.
  // Shells are counted through shared vertices: 1. The 6 boundary edges are one connected group
  // through vertex 0: 1 loop. V 5, E 6, F 2: euler 1.
  Expect e;
  e.vertices = 5;
  e.faces = 2;
  e.shells = 1;
  e.boundary_edges = 6;
  e.boundary_loops = 1;
  e.nonmanifold_edges = 0;
  e.nonmanifold_vertices = 1;
  e.inconsistent_edges = 0;
  e.degenerate_faces = 0;
  e.duplicate_faces = 0;
  e.unreferenced_vertices = 0;
  e.euler = 1;
  e.area = 1;
  e.bbox_diagonal = std::sqrt(8.0);
  check(diagnose_file("bowtie.ply"), e);
}

TEST_CASE("diagnose: zero-area and repeated-index faces", "[diagnose]") {
  // Faces: (0 1 3) good; (0 1 2) on the x axis, zero area; (0 3 3) repeated index.
  // Degenerate 2, of which 1 with a repeated index. All faces touch vertex 0: 1 shell.
  Expect e;
  e.vertices = 4;
  e.faces = 3;
  e.shells = 1;
  e.degenerate_faces = 2;
  e.repeated_index_faces = 1;
  e.duplicate_faces = 0;
  e.duplicate_vertices = 0;
  e.unreferenced_vertices = 0;
  e.invalid_vertices = 0;
  e.area = 0.5;
  check(diagnose_file("degenerate.ply"), e);
}

TEST_CASE("diagnose: exactly collinear corners, decided without epsilon", "[diagnose]") {
  // p, 2p, 4p with p = (0.1, 0.2, 0.3) are exactly collinear (scaling by 2 is exact), yet the
  // floating-point cross product of (2p - p) x (4p - p) is about 3e-17, not 0. Nudging the last
  // coordinate by one ulp makes the triangle a genuine (tiny) one.
  const double p[3] = {0.1, 0.2, 0.3};
  IndexedMesh m;
  for (double k : {1.0, 2.0, 4.0})
    for (double c : p) m.positions.push_back(k * c);
  m.triangles = {0, 1, 2};
  SECTION("collinear") {
    MeshDiagnosis d = diagnose_mesh(m);
    CHECK(d.degenerate_faces == 1);
    CHECK(d.repeated_index_faces == 0);
  }
  SECTION("one ulp off") {
    m.positions[8] = std::nextafter(m.positions[8], 2.0);
    MeshDiagnosis d = diagnose_mesh(m);
    CHECK(d.degenerate_faces == 0);
  }
}

TEST_CASE("diagnose: duplicate faces", "[diagnose]") {
  SECTION("same winding (1 2 0 repeats 0 1 2)") {
    // Each edge is used twice in the same direction: 3 inconsistent edges, no boundary.
    // V 3, E 3, F 2: euler 2.
    Expect e;
    e.vertices = 3;
    e.faces = 2;
    e.shells = 1;
    e.duplicate_faces = 1;
    e.boundary_edges = 0;
    e.boundary_loops = 0;
    e.nonmanifold_edges = 0;
    e.nonmanifold_vertices = 0;
    e.inconsistent_edges = 3;
    e.degenerate_faces = 0;
    e.euler = 2;
    e.area = 1;  // both copies count
    check(diagnose_file("duplicate_face.ply"), e);
  }
  SECTION("reversed winding (2 1 0 repeats 0 1 2)") {
    Expect e;
    e.vertices = 3;
    e.faces = 2;
    e.shells = 1;
    e.duplicate_faces = 1;
    e.boundary_edges = 0;
    e.boundary_loops = 0;
    e.nonmanifold_edges = 0;
    e.nonmanifold_vertices = 0;
    e.inconsistent_edges = 0;
    e.degenerate_faces = 0;
    e.euler = 2;
    e.area = 1;
    check(diagnose_file("duplicate_face_reversed.ply"), e);
  }
}

TEST_CASE("diagnose: duplicate vertices", "[diagnose]") {
  // An unwelded square: vertices 3 and 4 repeat 0 and 2, so the two triangles share no index:
  // 2 shells, 6 boundary edges in 2 loops. V 6, E 6, F 2: euler 2.
  Expect e;
  e.vertices = 6;
  e.faces = 2;
  e.duplicate_vertices = 2;
  e.shells = 2;
  e.boundary_edges = 6;
  e.boundary_loops = 2;
  e.nonmanifold_edges = 0;
  e.nonmanifold_vertices = 0;
  e.duplicate_faces = 0;
  e.unreferenced_vertices = 0;
  e.euler = 2;
  e.area = 1;
  e.bbox_diagonal = std::sqrt(2.0);
  check(diagnose_file("duplicate_vertices.ply"), e);
}

TEST_CASE("diagnose: unreferenced vertex", "[diagnose]") {
  // Tetrahedron plus (5,5,5) that no face uses. Euler counts referenced vertices only: 4 - 6 + 4.
  // The bounding box covers every finite vertex, used or not: diagonal |(5,5,5)| = sqrt 75.
  Expect e;
  e.vertices = 5;
  e.faces = 4;
  e.unreferenced_vertices = 1;
  e.shells = 1;
  e.boundary_edges = 0;
  e.euler = 2;
  e.bbox_diagonal = std::sqrt(75.0);
  check(diagnose_file("unreferenced_vertex.ply"), e);
}

TEST_CASE("diagnose: point clouds", "[diagnose]") {
  // No faces: every vertex is unreferenced, no shells, euler over referenced vertices is 0.
  for (const char* name : {"point_cloud.ply", "face_zero.ply"}) {
    INFO(name);
    Expect e;
    e.vertices = 5;
    e.faces = 0;
    e.shells = 0;
    e.boundary_edges = 0;
    e.boundary_loops = 0;
    e.nonmanifold_edges = 0;
    e.nonmanifold_vertices = 0;
    e.unreferenced_vertices = 5;
    e.duplicate_vertices = 0;
    e.euler = 0;
    e.area = 0;
    e.bbox_diagonal = sqrt3;
    check(diagnose_file(name), e);
  }
}

TEST_CASE("diagnose: triangulated polygons", "[diagnose]") {
  // Triangle + quad (fan: 2 triangles, 1 diagonal) + pentagon (3 triangles, 2 diagonals), each on
  // its own vertices: 3 shells, 3 + 4 + 5 = 12 boundary edges in 3 loops.
  // V 12, E 3 + 5 + 7 = 15, F 6: euler 3. Area 0.5 + 1 + 8 (shoelace of the pentagon).
  Expect e = clean();
  e.vertices = 12;
  e.faces = 6;
  e.shells = 3;
  e.boundary_edges = 12;
  e.boundary_loops = 3;
  e.euler = 3;
  e.area = 9.5;
  check(diagnose_file("polygons.ply"), e);
}

TEST_CASE("diagnose: what the reader left of short and invalid faces", "[diagnose]") {
  SECTION("short faces dropped: one triangle left") {
    Expect e = clean();
    e.vertices = 3;
    e.faces = 1;
    e.shells = 1;
    e.boundary_edges = 3;
    e.boundary_loops = 1;
    e.euler = 1;
    e.area = 0.5;
    check(diagnose_file("short_faces.ply"), e);
  }
  SECTION("invalid faces dropped: (0 2 1) and (1 2 3) share edge 1-2") {
    // V 4, E 5, F 2: euler 1; 4 boundary edges in 1 loop; orientation consistent (2->1, 1->2).
    Expect e = clean();
    e.vertices = 4;
    e.faces = 2;
    e.shells = 1;
    e.boundary_edges = 4;
    e.boundary_loops = 1;
    e.euler = 1;
    check(diagnose_file("bad_indices.ply"), e);
  }
}

TEST_CASE("diagnose: NaN and Inf vertices", "[diagnose]") {
  // Tetrahedron plus two unused vertices (NaN, 0, 0) and (0, Inf, -Inf): 2 invalid, 2 unreferenced;
  // the bounding box is of the finite vertices only.
  Expect e;
  e.vertices = 6;
  e.faces = 4;
  e.invalid_vertices = 2;
  e.unreferenced_vertices = 2;
  e.duplicate_vertices = 0;
  e.shells = 1;
  e.boundary_edges = 0;
  e.euler = 2;
  e.area = 1.5 + sqrt3 / 2;
  e.bbox_diagonal = sqrt3;
  MeshDiagnosis d = diagnose_file("nonfinite.ply");
  check(d, e);
  CHECK(std::isfinite(d.area));
  CHECK(std::isfinite(d.bbox_diagonal));
}

TEST_CASE("diagnose: meshes built in code", "[diagnose]") {
  SECTION("empty mesh") {
    MeshDiagnosis d = diagnose_mesh(IndexedMesh{});
    CHECK(d.vertices == 0);
    CHECK(d.faces == 0);
    CHECK(d.shells == 0);
    CHECK(d.boundary_edges == 0);
    CHECK(d.boundary_loops == 0);
    CHECK(d.unreferenced_vertices == 0);
    CHECK(d.euler_characteristic == 0);
    CHECK(d.area == 0);
    CHECK(d.bbox_diagonal == 0);
  }
  SECTION("closed 12-triangle cube") {
    gravifix::PlyData data = gravifix::read_ply(gftest::data_file("cube_open.ply"));
    IndexedMesh m = data.mesh;
    m.triangles.insert(m.triangles.end(), {4, 5, 6, 4, 6, 7});  // the missing top
    Expect e = clean();
    e.vertices = 8;
    e.faces = 12;
    e.shells = 1;
    e.boundary_edges = 0;
    e.boundary_loops = 0;
    e.euler = 2;  // 8 - 18 + 12
    e.area = 6;
    check(diagnose_mesh(m), e);
  }
  SECTION("tetrahedron with one face flipped") {
    // The flipped face runs each of its 3 edges in the same direction as its neighbour.
    IndexedMesh m;
    add_tetrahedron(m, 0);
    std::swap(m.triangles[1], m.triangles[2]);  // (0 2 1) -> (0 1 2)
    MeshDiagnosis d = diagnose_mesh(m);
    CHECK(d.inconsistent_edges == 3);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.euler_characteristic == 2);
  }
  SECTION("two disjoint tetrahedra") {
    IndexedMesh m;
    add_tetrahedron(m, 0);
    add_tetrahedron(m, 5);
    Expect e = clean();
    e.vertices = 8;
    e.faces = 8;
    e.shells = 2;
    e.boundary_edges = 0;
    e.euler = 4;
    e.bbox_diagonal = std::sqrt(36.0 + 1 + 1);  // [0,6] x [0,1] x [0,1]
    check(diagnose_mesh(m), e);
  }
  SECTION("two closed tetrahedra pinched at one vertex") {
    // The second tetrahedron's vertex 0 is replaced by the first's vertex 1: a closed surface with
    // a non-manifold vertex (2 fans) and no non-manifold edge. V 7, E 12, F 8: euler 3.
    IndexedMesh m;
    add_tetrahedron(m, 0);
    add_tetrahedron(m, 1);  // its vertex 4 = (1,0,0) coincides with vertex 1
    for (uint32_t& i : m.triangles)
      if (i == 4) i = 1;
    Expect e;
    e.vertices = 8;
    e.faces = 8;
    e.shells = 1;
    e.boundary_edges = 0;
    e.boundary_loops = 0;
    e.nonmanifold_edges = 0;
    e.nonmanifold_vertices = 1;
    e.inconsistent_edges = 0;
    e.unreferenced_vertices = 1;  // vertex 4 is now unused
    e.duplicate_vertices = 1;     // and it still repeats vertex 1's coordinates
    e.euler = 3;
    check(diagnose_mesh(m), e);
  }
  SECTION("two closed tetrahedra sharing an edge") {
    // The shared edge has 4 faces: 1 non-manifold edge. Around its end points all faces are
    // connected through that edge, so (by the same rule as the 3-face fin) no non-manifold vertex.
    // V 6, E 11, F 8: euler 3.
    IndexedMesh m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1};
    m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3,   // tetrahedron 0 1 2 3
                   0, 1, 4, 0, 5, 1, 0, 4, 5, 1, 5, 4};  // tetrahedron 0 1 4 5 (mirror image)
    Expect e;
    e.vertices = 6;
    e.faces = 8;
    e.shells = 1;
    e.boundary_edges = 0;
    e.nonmanifold_edges = 1;
    e.nonmanifold_vertices = 0;
    e.unreferenced_vertices = 0;
    e.duplicate_faces = 0;
    e.euler = 3;
    check(diagnose_mesh(m), e);
  }
}

TEST_CASE("diagnose: step timings", "[diagnose]") {
  gravifix::PlyData data = gravifix::read_ply(gftest::data_file("cube_open.ply"));
  std::vector<gravifix::StepTiming> timings;
  MeshDiagnosis with = diagnose_mesh(data.mesh, &timings);
  MeshDiagnosis without = diagnose_mesh(data.mesh);
  CHECK_FALSE(timings.empty());
  for (const auto& t : timings) {
    INFO(t.step);
    CHECK_FALSE(t.step.empty());
    CHECK(t.seconds >= 0);
  }
  CHECK(with.boundary_edges == without.boundary_edges);
  CHECK(with.euler_characteristic == without.euler_characteristic);
}

TEST_CASE("diagnose: welded shells count identical coordinates as one vertex", "[diagnose]") {
  // A unit square as two triangles, written as a soup (each face with its own corners): 2 shells
  // as written, 1 once the two pairs of identical corners are welded. Plus a separate triangle far
  // away (one more shell either way) and an unreferenced copy of a corner (it joins nothing).
  IndexedMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0,  0, 0, 0, 1, 1, 0, 0, 1, 0,  5, 5, 5, 6, 5, 5, 5, 6, 5,  1, 1, 0};
  m.triangles = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const MeshDiagnosis d = diagnose_mesh(m);
  CHECK(d.shells == 3);
  CHECK(d.welded_shells == 2);
  CHECK(d.duplicate_vertices == 3);
  CHECK(d.unreferenced_vertices == 1);
  // Welded input: the two counts agree.
  IndexedMesh w;
  w.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  w.triangles = {0, 1, 2, 0, 2, 3};
  CHECK(diagnose_mesh(w).shells == 1);
  CHECK(diagnose_mesh(w).welded_shells == 1);
}
