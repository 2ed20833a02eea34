// Exact triangle-triangle tests, the shared-vertex / shared-edge rules of
// faces_intersect_improperly, and find_self_intersections on small meshes.
#include <catch2/catch.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "mesh/self_intersections.hpp"
#include "mesh/triangle_intersection.hpp"
#include "core/indexed_mesh.hpp"

namespace {

using gravifix::faces_intersect_improperly;
using gravifix::find_self_intersections;
using gravifix::IndexedMesh;
using gravifix::triangles_intersect;

struct V {
  double x, y, z;
};

bool intersect(const V& p0, const V& p1, const V& p2, const V& q0, const V& q1, const V& q2) {
  const bool r = triangles_intersect(&p0.x, &p1.x, &p2.x, &q0.x, &q1.x, &q2.x);
  // The answer must not depend on the order of the triangles or of their corners.
  REQUIRE(triangles_intersect(&q0.x, &q1.x, &q2.x, &p0.x, &p1.x, &p2.x) == r);
  REQUIRE(triangles_intersect(&p1.x, &p2.x, &p0.x, &q2.x, &q1.x, &q0.x) == r);
  REQUIRE(triangles_intersect(&q1.x, &q0.x, &q2.x, &p0.x, &p2.x, &p1.x) == r);
  return r;
}

// faces_intersect_improperly on a vertex list; checked for symmetry and corner rotation.
bool improper(const std::vector<V>& verts, std::vector<uint32_t> a, std::vector<uint32_t> b) {
  const double* pos = &verts[0].x;
  const bool r = faces_intersect_improperly(pos, a.data(), b.data());
  REQUIRE(faces_intersect_improperly(pos, b.data(), a.data()) == r);
  const uint32_t a_rot[3] = {a[1], a[2], a[0]}, b_rot[3] = {b[2], b[0], b[1]};
  REQUIRE(faces_intersect_improperly(pos, a_rot, b_rot) == r);
  return r;
}

IndexedMesh make_mesh(const std::vector<V>& verts, const std::vector<uint32_t>& tris) {
  IndexedMesh m;
  for (const V& v : verts) m.positions.insert(m.positions.end(), {v.x, v.y, v.z});
  m.triangles = tris;
  return m;
}

// All pairs, for reference on small meshes.
std::vector<std::pair<uint32_t, uint32_t>> brute_force(const IndexedMesh& m) {
  std::vector<std::pair<uint32_t, uint32_t>> out;
  const auto n = static_cast<uint32_t>(m.face_count());
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = i + 1; j < n; ++j)
      if (faces_intersect_improperly(m.positions.data(), &m.triangles[3 * i], &m.triangles[3 * j]))
        out.emplace_back(i, j);
  return out;
}

// A (n+1) x (n+1) vertex grid on z = height(x, y), two triangles per cell.
IndexedMesh grid(int n, double (*height)(double, double), double origin_z = 0.0) {
  IndexedMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.insert(m.positions.end(), {double(i), double(j), origin_z + height(i, j)});
  auto id = [n](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

double flat(double, double) { return 0.0; }
double bumpy(double x, double y) { return 0.3 * std::sin(0.9 * x) * std::cos(1.3 * y); }

}  // namespace

TEST_CASE("triangles_intersect: crossing and disjoint", "[intersection]") {
  const V p0{0, 0, 0}, p1{2, 0, 0}, p2{0, 2, 0};
  // A vertical triangle in the plane x = 0.5 piercing p.
  CHECK(intersect(p0, p1, p2, {0.5, -1, -1}, {0.5, -1, 1}, {0.5, 3, 0}));
  // Parallel plane above, and a distant vertical triangle.
  CHECK_FALSE(intersect(p0, p1, p2, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}));
  CHECK_FALSE(intersect(p0, p1, p2, {5, -1, -1}, {5, -1, 1}, {5, 3, 0}));
  // The plane of q cuts p, but q itself passes beside it (beyond the hypotenuse).
  CHECK_FALSE(intersect(p0, p1, p2, {1.5, 1.5, -1}, {1.5, 1.5, 1}, {3, 3, 0}));
  // A triangle standing on edge through the interior of another.
  CHECK(intersect({0, 0, 0}, {2, 0, 0}, {1, 2, 0}, {1, 1, -1}, {1, 1, 1}, {1, -2, 0}));
}

TEST_CASE("triangles_intersect: touching counts", "[intersection]") {
  const V p0{0, 0, 0}, p1{2, 0, 0}, p2{0, 2, 0};
  // A vertex of q resting on the interior of p.
  CHECK(intersect(p0, p1, p2, {0.5, 0.5, 0}, {1, 1, 1}, {0, 1, 1}));
  // ... lifted by a tiny amount: no contact.
  CHECK_FALSE(intersect(p0, p1, p2, {0.5, 0.5, 1e-30}, {1, 1, 1}, {0, 1, 1}));
  // Vertex on vertex.
  CHECK(intersect(p0, p1, p2, {0, 0, 0}, {-1, 0, 1}, {0, -1, 1}));
  // Vertex exactly on p's hypotenuse x + y = 2, and one ulp outside it.
  CHECK(intersect(p0, p1, p2, {1, 1, 0}, {1, 1, 1}, {2, 2, 1}));
  CHECK_FALSE(intersect(p0, p1, p2, {std::nextafter(1.0, 2.0), 1, 0}, {1, 1, 1}, {2, 2, 1}));
  // Edge against edge at a single point, in different planes.
  CHECK(intersect(p0, p1, p2, {1, 1, -1}, {1, 1, 1}, {3, 3, 0}));
  // An edge of q lying in p's plane, inside p; and in p's plane but outside p.
  CHECK(intersect(p0, p1, p2, {0.5, 0.2, 0}, {0.2, 0.5, 0}, {0.3, 0.3, 1}));
  CHECK_FALSE(intersect(p0, p1, p2, {3, 0.2, 0}, {0.2, 3, 0}, {1, 1, 1}));
  // An edge of q lying in p's plane and crossing p's boundary.
  CHECK(intersect(p0, p1, p2, {-1, 0.5, 0}, {1, 0.5, 0}, {0, 0.5, 1}));
}

TEST_CASE("triangles_intersect: coplanar", "[intersection]") {
  const V p0{0, 0, 0}, p1{2, 0, 0}, p2{0, 2, 0};
  CHECK(intersect(p0, p1, p2, {0.5, 0.5, 0}, {3, 0.5, 0}, {0.5, 3, 0}));     // overlap
  CHECK(intersect(p0, p1, p2, {1, 1, 0}, {3, 1, 0}, {1, 3, 0}));             // touch at a point
  CHECK_FALSE(intersect(p0, p1, p2, {1.1, 1.1, 0}, {3, 1.1, 0}, {1.1, 3, 0}));  // disjoint
  CHECK(intersect(p0, p1, p2, {0.2, 0.2, 0}, {0.5, 0.2, 0}, {0.2, 0.5, 0}));  // contained
  CHECK(intersect(p0, p1, p2, {-1, -1, 0}, {5, -1, 0}, {-1, 5, 0}));          // containing
  CHECK(intersect(p0, p1, p2, {2, 0, 0}, {3, 0, 0}, {2, 1, 0}));              // vertex-vertex
  CHECK(intersect(p0, p1, p2, {1, 0, 0}, {1, -1, 0}, {2, -1, 0}));            // vertex on edge
  CHECK(intersect(p0, p1, p2, {0.5, 0, 0}, {1.5, 0, 0}, {1, -1, 0}));         // shared edge part
  CHECK_FALSE(intersect(p0, p1, p2, {0, -0.5, 0}, {2, -0.5, 0}, {1, -1, 0}));  // parallel edges
  // A tilted common plane x + 2y + 3z = 6 (integer points): exercises the projection choice.
  const V a{6, 0, 0}, b{0, 3, 0}, c{0, 0, 2};
  CHECK(intersect(a, b, c, {2, 2, 0}, {0, 0, 2}, {3, 0, 1}));
  CHECK(intersect(a, b, c, {6, 0, 0}, {8, -1, 0}, {9, 0, -1}));     // vertex-vertex in plane
  CHECK_FALSE(intersect(a, b, c, {8, -1, 0}, {9, 0, -1}, {6, 3, -2}));  // same plane, outside
  // A plane containing a coordinate axis direction (projection must avoid the degenerate one).
  CHECK(intersect({0, 0, 0}, {1, 1, 0}, {0, 0, 1}, {0.5, 0.5, 0.2}, {2, 2, 0.2}, {0.5, 0.5, 3}));
  CHECK_FALSE(intersect({0, 0, 0}, {1, 1, 0}, {0, 0, 1}, {2, 2, 0}, {3, 3, 0}, {2, 2, 1}));
}

TEST_CASE("faces_intersect_improperly: shared edge", "[intersection]") {
  // Vertices 0 and 1 form the shared edge; 2, 3, 4, 5 are candidate opposite corners.
  const std::vector<V> verts = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0},
                                {0.5, 0, 1}, {0.3, 0.5, 0}, {0.5, 1, 0}};
  CHECK_FALSE(improper(verts, {0, 1, 2}, {1, 0, 3}));  // flat, opposite sides
  CHECK_FALSE(improper(verts, {0, 1, 2}, {1, 0, 4}));  // folded 90 degrees
  CHECK(improper(verts, {0, 1, 2}, {1, 0, 5}));        // folded flat onto each other
  CHECK(improper(verts, {0, 1, 2}, {0, 1, 5}));        // same, inconsistent orientation
  CHECK(improper(verts, {0, 1, 2}, {1, 0, 6}));        // opposite corner duplicated (by position)
}

TEST_CASE("faces_intersect_improperly: shared vertex", "[intersection]") {
  // Vertex 0 is shared.
  const std::vector<V> verts = {
      {0, 0, 0},                  // 0 shared
      {2, 0, 0},  {0, 2, 0},      // 1, 2: face A in z = 0
      {-2, 0, 0}, {0, -2, 0},     // 3, 4: coplanar, opposite quadrant
      {1, 1, 1},  {-1, 1, 1},     // 5, 6: above, only touching at 0
      {1, 0.5, -1}, {0.5, 1, 1},  // 7, 8: edge 7-8 pierces A's interior
      {2, -1, 0},  {1, 2, 0},     // 9, 10: coplanar, overlapping sectors
      {1, 1, 0},  {2, 2, 1},      // 11, 12: 11 on A's opposite edge (touch beyond 0)
  };
  CHECK_FALSE(improper(verts, {0, 1, 2}, {0, 3, 4}));  // coplanar, touching only at 0
  CHECK_FALSE(improper(verts, {0, 1, 2}, {0, 6, 5}));  // above, touching only at 0
  CHECK(improper(verts, {0, 1, 2}, {0, 7, 8}));        // penetration
  CHECK(improper(verts, {0, 1, 2}, {0, 9, 10}));       // coplanar overlap
  CHECK(improper(verts, {0, 1, 2}, {0, 11, 12}));      // touching at a second point
  // A fan neighbour that shares vertex 0 and lies beside A in the plane: proper.
  const std::vector<V> fan = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 1, 0}};
  CHECK_FALSE(improper(fan, {0, 1, 2}, {0, 2, 3}));  // shares an edge
  const std::vector<V> fan2 = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {-1, 0, 0}};
  CHECK_FALSE(improper(fan2, {0, 1, 2}, {0, 3, 4}));  // sectors meet only at 0
}

TEST_CASE("faces_intersect_improperly: no shared index, identical, degenerate", "[intersection]") {
  const std::vector<V> verts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {-1, 0, 1},
                                {0, -1, 1}, {2, 0, 0}, {0.5, 0.5, 0}};
  CHECK(improper(verts, {0, 1, 2}, {3, 4, 5}));  // vertex 3 duplicates vertex 0: a contact
  CHECK(improper(verts, {0, 1, 2}, {0, 1, 2}));  // the same face twice
  CHECK(improper(verts, {0, 1, 2}, {2, 1, 0}));  // ... with the other orientation
  CHECK_FALSE(improper(verts, {0, 1, 1}, {0, 1, 2}));  // repeated index
  CHECK_FALSE(improper(verts, {0, 1, 6}, {0, 1, 2}));  // collinear corners
  CHECK_FALSE(improper(verts, {0, 6, 1}, {3, 4, 5}));  // collinear, even though touching
  CHECK_FALSE(improper(verts, {1, 7, 2}, {0, 1, 2}));  // collinear: 7 on edge 1-2
}

TEST_CASE("find_self_intersections: closed tetrahedron has none", "[intersection]") {
  const IndexedMesh m = make_mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                                  {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2});
  const auto r = find_self_intersections(m);
  CHECK(r.pairs.empty());
  CHECK(r.candidate_pairs == 6);
}

TEST_CASE("find_self_intersections: two crossing triangles", "[intersection]") {
  const IndexedMesh m = make_mesh({{0, 0, 0}, {2, 0, 0}, {1, 2, 0}, {1, 1, -1}, {1, 1, 1}, {1, -2, 0}},
                                  {0, 1, 2, 3, 4, 5});
  const auto r = find_self_intersections(m);
  REQUIRE(r.pairs.size() == 1);
  CHECK(r.pairs[0] == std::make_pair(0u, 1u));
  CHECK(r.candidate_pairs == 1);
}

TEST_CASE("find_self_intersections: empty, skipped and duplicated faces", "[intersection]") {
  CHECK(find_self_intersections(IndexedMesh{}).pairs.empty());
  // Face 1 has an out-of-range index, face 2 a repeated index, face 3 is collinear, face 4
  // duplicates face 0.
  const IndexedMesh m = make_mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}},
                                  {0, 1, 2, 0, 1, 99, 0, 0, 2, 0, 1, 3, 2, 0, 1});
  const auto r = find_self_intersections(m);
  REQUIRE(r.pairs.size() == 1);
  CHECK(r.pairs[0] == std::make_pair(0u, 4u));

  // A face with a NaN coordinate is skipped too.
  IndexedMesh with_nan = make_mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, -1}, {0.2, 0.2, 1}, {2, 2, 0}},
                                   {0, 1, 2, 3, 4, 5});
  CHECK(find_self_intersections(with_nan).pairs.size() == 1);
  with_nan.positions[3 * 5 + 2] = std::nan("");
  CHECK(find_self_intersections(with_nan).pairs.empty());
}

TEST_CASE("find_self_intersections: smooth and flat grids have none", "[intersection]") {
  for (auto height : {flat, bumpy}) {
    const IndexedMesh m = grid(20, height);
    const auto r = find_self_intersections(m);
    CHECK(r.pairs.empty());
    // Every interior face has 12 faces sharing a vertex, all of them candidates.
    CHECK(r.candidate_pairs >= m.face_count() * 5);
  }
}

TEST_CASE("find_self_intersections: a vertex pushed through another sheet", "[intersection]") {
  // Two parallel 6x6 sheets, z = 0 and z = 1, in one mesh; vertex (3, 3) of the upper sheet is
  // pushed down to z = -0.5, so the six faces of its fan pierce the lower sheet.
  IndexedMesh lower = grid(6, flat, 0.0);
  IndexedMesh upper = grid(6, flat, 1.0);
  const uint32_t pushed = 3 * 7 + 3;
  upper.positions[3 * pushed + 2] = -0.5;
  IndexedMesh m = lower;
  const auto offset = static_cast<uint32_t>(lower.vertex_count());
  const auto lower_faces = static_cast<uint32_t>(lower.face_count());
  m.positions.insert(m.positions.end(), upper.positions.begin(), upper.positions.end());
  for (uint32_t v : upper.triangles) m.triangles.push_back(v + offset);

  const auto r = find_self_intersections(m);
  CHECK(r.pairs == brute_force(m));
  REQUIRE(!r.pairs.empty());
  // Every pair couples a lower-sheet face with an upper face incident to the pushed vertex.
  std::vector<bool> upper_hit(m.face_count(), false);
  for (auto [a, b] : r.pairs) {
    CHECK(a < lower_faces);
    CHECK(b >= lower_faces);
    const uint32_t* t = &m.triangles[3 * b];
    CHECK((t[0] == pushed + offset || t[1] == pushed + offset || t[2] == pushed + offset));
    upper_hit[b] = true;
  }
  int fan = 0;
  for (bool h : upper_hit) fan += h;
  CHECK(fan == 6);  // the vertex has valence 6 in this triangulation
  // The fan crosses z = 0 along a hexagon whose corners lie on the spokes of lower vertex
  // (3, 3), a third of the way out (same triangulation, so the spokes line up). Each fan face's
  // side of the hexagon lies in the lower face of its own sector and touches, at its two ends,
  // the two neighbouring sectors: 6 x 3 pairs.
  CHECK(r.pairs.size() == 18);
}

TEST_CASE("find_self_intersections: folded grid against brute force, deterministic", "[intersection]") {
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> jitter(-2, 2);
  for (int iter = 0; iter < 20; ++iter) {
    // Vertices on a coarse integer lattice, jittered so that folds, touching and coplanar
    // overlaps are frequent.
    IndexedMesh m = grid(8, flat);
    for (double& c : m.positions) c = c * 2 + jitter(rng);
    const auto r = find_self_intersections(m);
    REQUIRE(r.pairs == brute_force(m));
    const auto again = find_self_intersections(m);
    CHECK(again.pairs == r.pairs);
    CHECK(again.candidate_pairs == r.candidate_pairs);
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    const auto serial = find_self_intersections(m);
    CHECK(serial.pairs == r.pairs);
    CHECK(serial.candidate_pairs == r.candidate_pairs);
  }
}

TEST_CASE("find_self_intersections: vertex fans that wind around twice or fold back", "[intersection]") {
  // The search skips the exact tests around a vertex whose fan projects one-to-one; these fans
  // are manifold and consistently oriented but do not, so every pair must still be decided.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> height(-1.0, 1.0), radius(0.5, 2.0);
  int intersecting_fans = 0;
  for (int iter = 0; iter < 200; ++iter) {
    const int n = 3 + iter % 9;
    const double winding = iter % 4 == 0 ? 1.0 : (iter % 4 == 1 ? 2.0 : (iter % 4 == 2 ? 0.9 : 1.7));
    const bool closed = iter % 8 < 4;
    std::vector<V> verts = {{0, 0, 0}};
    const int ring = closed ? n : n + 1;
    for (int i = 0; i < ring; ++i) {
      const double a = 2 * std::numbers::pi * winding * i / n;
      const double r = radius(rng);
      verts.push_back({r * std::cos(a), r * std::sin(a), (iter % 3 == 0 ? 0.1 : 1.0) * height(rng)});
    }
    if (iter % 5 == 0) verts[1 + iter % ring].z = 0;  // some ring vertices in the centre's plane
    std::vector<uint32_t> tris;
    for (int i = 0; i < n; ++i) {
      tris.insert(tris.end(), {0u, uint32_t(1 + i), uint32_t(1 + (i + 1) % ring)});
      if (iter % 7 == 3 && i == n / 2) std::swap(tris[tris.size() - 1], tris[tris.size() - 2]);  // flipped face
    }
    const IndexedMesh m = make_mesh(verts, tris);
    const auto expected = brute_force(m);
    INFO("fan " << iter << ": " << n << " faces, winding " << winding << (closed ? ", closed" : ", open"));
    REQUIRE(find_self_intersections(m).pairs == expected);
    intersecting_fans += !expected.empty();
  }
  CHECK(intersecting_fans > 20);  // the cases really exercise the pair tests
}

TEST_CASE("find_self_intersections: a scan far from the origin (georeferenced) costs and finds the same", "[intersection]") {
  // At 4e6 a float steps by 0.25: boxes taken in absolute floats would all overlap here (cells of
  // 1/8), and the candidate pairs would grow with the square of the face count. The offsets are
  // exactly representable, so the folded grid is the same up to translation and exact predicates
  // must give the same pairs.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> jitter(-2, 2);
  for (int iter = 0; iter < 5; ++iter) {
    IndexedMesh m = grid(30, flat);
    for (double& c : m.positions) c = (c * 2 + jitter(rng)) / 16;
    IndexedMesh far = m;
    for (std::size_t v = 0; v < far.vertex_count(); ++v) {
      far.positions[3 * v] += 512 * 1024.0;
      far.positions[3 * v + 1] += 4 * 1024 * 1024.0;
      far.positions[3 * v + 2] += 300.0;
    }
    const auto near_r = find_self_intersections(m);
    const auto far_r = find_self_intersections(far);
    REQUIRE(far_r.pairs == near_r.pairs);
    CHECK(far_r.candidate_pairs <= near_r.candidate_pairs + near_r.candidate_pairs / 2 + 64);
  }
}

TEST_CASE("find_self_intersections: huge and tiny scales find the same pairs", "[intersection]") {
  // Scaling by a power of two is exact, so the pairs must not change. At 2^66 (~7e19) Embree's
  // float traversal overflowed and lost most pairs (24 of 298 found on a probe's mesh at 1e20).
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> jitter(-2, 2);
  for (int iter = 0; iter < 3; ++iter) {
    IndexedMesh m = grid(30, flat);
    for (double& c : m.positions) c = (c * 2 + jitter(rng)) / 16;
    const auto base = find_self_intersections(m);
    REQUIRE_FALSE(base.pairs.empty());
    for (int e : {66, 100, -100}) {
      INFO("scaled by 2^" << e);
      IndexedMesh scaled = m;
      for (double& c : scaled.positions) c = std::ldexp(c, e);
      const auto r = find_self_intersections(scaled);
      CHECK(r.pairs == base.pairs);
    }
  }
}

TEST_CASE("find_self_intersections: features far below float resolution", "[intersection]") {
  // Around 12345.678 a float step is ~1e-3; these faces are 1e-7 wide and separated by single
  // double ulps, so only the conservative float boxes and the exact test keep the answer right.
  const double o = 12345.678, s = 1e-7;
  const double touch_x = o + 2 * s;
  const std::vector<V> verts = {
      {o, o, o},         {o + s, o, o},     {o, o + s, o},           // 0: in z = o
      {o + s / 4, o + s / 4, o - s}, {o + s / 4, o + s / 4, o + s}, {o + s, o + s, o},  // 1: pierces 0
      {touch_x, o, o},   {touch_x + s, o, o}, {touch_x, o + s, o},  // 2: in z = o
      {touch_x, o, o},   {touch_x - s, o, o + s}, {touch_x - s, o + s, o + s},  // 3: touches 2 at a vertex
      {std::nextafter(touch_x, 0.0), o + s, o}, {touch_x - s, o + s, o - s},
      {touch_x - s, o + 2 * s, o},  // 4: one ulp left of face 2's left edge: no contact
  };
  std::vector<uint32_t> tris;
  for (uint32_t v = 0; v < verts.size(); ++v) tris.push_back(v);
  const IndexedMesh m = make_mesh(verts, tris);
  const auto r = find_self_intersections(m);
  CHECK(r.pairs == brute_force(m));
  CHECK(r.pairs == std::vector<std::pair<uint32_t, uint32_t>>{{0, 1}, {2, 3}});
}

namespace {

// `n` triangles, each from x = -1 to 1, y = -1 to 1 and z = 0.5 to 1 at least: every pair of
// boxes overlaps, and most pairs cross (a triangle soup).
IndexedMesh soup(uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  IndexedMesh m;
  for (uint32_t i = 0; i < n; ++i) {
    m.positions.insert(m.positions.end(), {-1.0, -1.0 + u(rng) * 0.1, u(rng), 1.0, 1.0 + u(rng) * 0.1, u(rng),
                                           u(rng), u(rng), 1.0});
    m.triangles.insert(m.triangles.end(), {3 * i, 3 * i + 1, 3 * i + 2});
  }
  return m;
}

}  // namespace

TEST_CASE("find_self_intersections: the candidate cap stops exactly past the cap, whatever the thread count",
          "[intersection]") {
  const IndexedMesh m = soup(300, 7);
  const auto exact = find_self_intersections(m);
  REQUIRE(exact.complete);
  REQUIRE(exact.candidate_pairs == 300u * 299u / 2u);  // every pair of boxes overlaps
  REQUIRE(exact.pairs.size() > 10000);                // and most pairs cross
  const int threads = GENERATE(1, 2);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  // At the cap: the whole count, the same pairs.
  const auto at = find_self_intersections(m, exact.candidate_pairs);
  CHECK(at.complete);
  CHECK(at.pairs == exact.pairs);
  CHECK(at.candidate_pairs == exact.candidate_pairs);
  // One below: nothing decided, and the result says so.
  for (uint64_t cap : {exact.candidate_pairs - 1, uint64_t{1000}, uint64_t{1}}) {
    const auto over = find_self_intersections(m, cap);
    CHECK_FALSE(over.complete);
    CHECK(over.pairs.empty());
    CHECK(over.candidate_pairs == cap + 1);
  }
}

TEST_CASE("find_self_intersections: pairs sharing corners count toward the cap", "[intersection]") {
  // A fan of 200 faces around one vertex, folded so that neighbours cross: the candidates are the
  // pairs at the shared centre (19,900), not the BVH's.
  IndexedMesh m;
  m.positions = {0, 0, 0};
  const uint32_t n = 200;
  for (uint32_t i = 0; i <= n; ++i) {
    const double a = 7.0 * std::numbers::pi * i / n;  // winds around three and a half times
    m.positions.insert(m.positions.end(), {std::cos(a), std::sin(a), 0.01 * i});
  }
  for (uint32_t i = 1; i <= n; ++i) m.triangles.insert(m.triangles.end(), {0, i, i + 1});
  const auto exact = find_self_intersections(m);
  REQUIRE(exact.complete);
  REQUIRE(exact.candidate_pairs >= n * (n - 1) / 2);
  CHECK(find_self_intersections(m, exact.candidate_pairs).pairs == exact.pairs);
  CHECK_FALSE(find_self_intersections(m, exact.candidate_pairs - 1).complete);
  CHECK_FALSE(find_self_intersections(m, 100).complete);  // past 3x the cap at the corner alone
}

TEST_CASE("find_self_intersections: a scanned surface is far inside the cap, and capped finds the same", "[intersection]") {
  IndexedMesh m = grid(60, [](double x, double y) { return 0.1 * std::sin(5 * x) * std::cos(3 * y); });
  const auto exact = find_self_intersections(m);
  CHECK(exact.candidate_pairs < 16 * m.face_count());
  const auto capped = find_self_intersections(m, gravifix::intersection_candidate_cap(m.face_count()));
  CHECK(capped.complete);
  CHECK(capped.pairs == exact.pairs);
  CHECK(capped.candidate_pairs == exact.candidate_pairs);
}


TEST_CASE("find_self_intersections_touching: the full search's pairs that have an open face", "[intersection]") {
  // Folded grids (many pairs, adjacent and not) and a shuffled copy (searched in canonical order),
  // each with open flags at random densities: the pairs found are exactly the full search's pairs
  // with at least one open face, whatever the thread count.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> jitter(-2, 2);
  std::uniform_real_distribution<double> coin(0.0, 1.0);
  int nonempty = 0;
  for (int iter = 0; iter < 24; ++iter) {
    IndexedMesh m = grid(iter < 12 ? 8 : 200, flat);
    for (double& c : m.positions) c = c * 2 + jitter(rng);
    if (iter % 3 == 2) {  // faces listed at random: not a local numbering
      std::vector<uint32_t> order(m.face_count());
      for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
      std::shuffle(order.begin(), order.end(), rng);
      std::vector<uint32_t> t(m.triangles.size());
      for (std::size_t i = 0; i < order.size(); ++i) std::copy_n(&m.triangles[3 * std::size_t(order[i])], 3, &t[3 * i]);
      m.triangles.swap(t);
    }
    const double density = iter % 4 == 0 ? 0.0 : (iter % 4 == 1 ? 0.02 : (iter % 4 == 2 ? 0.3 : 1.0));
    std::vector<uint8_t> open(m.face_count());
    for (uint8_t& o : open) o = coin(rng) < density;
    const auto all = find_self_intersections(m).pairs;
    std::vector<std::pair<uint32_t, uint32_t>> expected;
    for (auto [a, b] : all)
      if (open[a] || open[b]) expected.emplace_back(a, b);
    INFO("grid " << iter << ", open density " << density << ", " << all.size() << " pairs in all");
    REQUIRE(gravifix::find_self_intersections_touching(m, open).pairs == expected);
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    CHECK(gravifix::find_self_intersections_touching(m, open).pairs == expected);
    nonempty += !expected.empty() && expected.size() < all.size();
  }
  CHECK(nonempty >= 8);  // open flags that keep some pairs and drop others
  const IndexedMesh m = grid(4, flat);
  CHECK_THROWS_AS(gravifix::find_self_intersections_touching(m, std::vector<uint8_t>(3, 1)), std::invalid_argument);
}
