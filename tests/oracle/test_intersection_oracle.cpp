// Differential tests against CGAL, an independent exact implementation: orient2d/orient3d
// against CGAL::orientation, triangles_intersect against CGAL::do_intersect on Triangle_3
// (Epick's predicates, including do_intersect, are filtered and exact), and
// find_self_intersections against CGAL::Polygon_mesh_processing::self_intersections, which uses
// the same notion (faces sharing a vertex or an edge intersect only beyond it).
// Inputs are biased towards degeneracy: small integer grids (coincident points, coplanar
// triangles, vertices on edges), points of one triangle's plane perturbed by a few ulps, and
// plain random doubles. CGAL stays confined to this file.
#include <catch2/catch.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "mesh/exact_predicates.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/triangle_intersection.hpp"
#include "core/indexed_mesh.hpp"

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using P3 = std::array<double, 3>;

struct Tri {
  P3 v[3];
};

Point to_cgal(const P3& p) { return Point(p[0], p[1], p[2]); }

bool degenerate(const Tri& t) {
  return CGAL::collinear(to_cgal(t.v[0]), to_cgal(t.v[1]), to_cgal(t.v[2]));
}

bool cgal_intersect(const Tri& p, const Tri& q) {
  const K::Triangle_3 a(to_cgal(p.v[0]), to_cgal(p.v[1]), to_cgal(p.v[2]));
  const K::Triangle_3 b(to_cgal(q.v[0]), to_cgal(q.v[1]), to_cgal(q.v[2]));
  return CGAL::do_intersect(a, b);
}

bool ours(const Tri& p, const Tri& q) {
  return gravifix::triangles_intersect(p.v[0].data(), p.v[1].data(), p.v[2].data(),
                                       q.v[0].data(), q.v[1].data(), q.v[2].data());
}

// GRAVIFIX_ORACLE_SCALE=k multiplies the number of random cases, for longer stress runs.
int scale() {
  static const int k = [] {
    const char* s = std::getenv("GRAVIFIX_ORACLE_SCALE");
    return s ? std::max(1, std::atoi(s)) : 1;
  }();
  return k;
}

double nudge(double x, int ulps) {
  const double toward = ulps > 0 ? std::numeric_limits<double>::infinity()
                                 : -std::numeric_limits<double>::infinity();
  for (int i = 0; i < std::abs(ulps); ++i) x = std::nextafter(x, toward);
  return x;
}

// Compares one pair (skipping degenerate triangles, outside the precondition); counts outcomes.
struct Tally {
  long compared = 0, intersecting = 0;
  void check(const Tri& p, const Tri& q) {
    if (degenerate(p) || degenerate(q)) return;
    const bool expected = cgal_intersect(p, q);
    INFO("p = (" << p.v[0][0] << "," << p.v[0][1] << "," << p.v[0][2] << ") (" << p.v[1][0] << ","
                 << p.v[1][1] << "," << p.v[1][2] << ") (" << p.v[2][0] << "," << p.v[2][1] << ","
                 << p.v[2][2] << ")");
    INFO("q = (" << q.v[0][0] << "," << q.v[0][1] << "," << q.v[0][2] << ") (" << q.v[1][0] << ","
                 << q.v[1][1] << "," << q.v[1][2] << ") (" << q.v[2][0] << "," << q.v[2][1] << ","
                 << q.v[2][2] << ")");
    REQUIRE(ours(p, q) == expected);
    ++compared;
    intersecting += expected;
  }
};

}  // namespace

TEST_CASE("oracle: orient2d / orient3d against CGAL::orientation", "[oracle]") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> coord(-100.0, 100.0);
  std::uniform_real_distribution<double> param(-1.5, 1.5);
  std::uniform_int_distribution<int> ulps(-3, 3);
  std::uniform_int_distribution<int> grid(0, 3);
  long zeros = 0;
  for (int iter = 0; iter < 40000 * scale(); ++iter) {
    P3 a, b, c, d;
    if (iter % 2) {
      for (int k = 0; k < 3; ++k) {
        a[k] = coord(rng);
        b[k] = coord(rng);
        c[k] = coord(rng);
      }
      const double s = param(rng), t = param(rng);
      for (int k = 0; k < 3; ++k) d[k] = nudge(a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]), ulps(rng));
    } else {
      for (P3* p : {&a, &b, &c, &d})
        for (double& x : *p) x = 0.1 * grid(rng);  // 0.1, 0.2, 0.3: not exact, nearly coplanar
    }
    // CGAL: POSITIVE when d is on the positive side of (a, b, c), i.e. det(b-a, c-a, d-a) > 0;
    // Shewchuk's orient3d has the opposite sign.
    const int expected3 = -static_cast<int>(CGAL::orientation(to_cgal(a), to_cgal(b), to_cgal(c), to_cgal(d)));
    REQUIRE(gravifix::exact::orient3d(a.data(), b.data(), c.data(), d.data()) == expected3);
    zeros += expected3 == 0;
    const K::Point_2 a2(a[0], a[1]), b2(b[0], b[1]), d2(d[0], d[1]);
    const double a2d[2] = {a[0], a[1]}, b2d[2] = {b[0], b[1]}, d2d[2] = {d[0], d[1]};
    REQUIRE(gravifix::exact::orient2d(a2d, b2d, d2d) == static_cast<int>(CGAL::orientation(a2, b2, d2)));
    REQUIRE(gravifix::exact::collinear3d(a.data(), b.data(), d.data()) ==
            CGAL::collinear(to_cgal(a), to_cgal(b), to_cgal(d)));
  }
  CHECK(zeros > 0);
}

TEST_CASE("oracle: triangles_intersect against CGAL::do_intersect", "[oracle]") {
  std::mt19937_64 rng(2024);
  std::uniform_int_distribution<int> small(0, 3);
  std::uniform_int_distribution<int> tiny(-1, 1);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> bary(-0.5, 1.5);
  std::uniform_int_distribution<int> ulps(-2, 2);

  SECTION("small integer grid: coincidences, touching and coplanarity everywhere") {
    Tally tally;
    for (int iter = 0; iter < 30000 * scale(); ++iter) {
      Tri p, q;
      for (Tri* t : {&p, &q})
        for (P3& v : t->v)
          for (double& x : v) x = small(rng);
      tally.check(p, q);
    }
    INFO("compared " << tally.compared << ", intersecting " << tally.intersecting);
    CHECK(tally.intersecting > tally.compared / 10);
    CHECK(tally.intersecting < tally.compared);
  }

  SECTION("shared points drawn from a small pool") {
    Tally tally;
    for (int iter = 0; iter < 20000 * scale(); ++iter) {
      P3 pool[8];
      for (P3& v : pool)
        for (double& x : v) x = small(rng) - 0.5 * (iter % 3 == 0);  // sometimes half-integers
      std::uniform_int_distribution<int> pick(0, 7);
      Tri p, q;
      for (Tri* t : {&p, &q})
        for (P3& v : t->v) v = pool[pick(rng)];
      tally.check(p, q);
    }
    INFO("compared " << tally.compared << ", intersecting " << tally.intersecting);
    CHECK(tally.intersecting > tally.compared / 10);
    CHECK(tally.intersecting < tally.compared);
  }

  SECTION("coplanar on tilted integer planes, and one unit off the plane") {
    Tally tally;
    for (int iter = 0; iter < 20000 * scale(); ++iter) {
      P3 o, u, w;
      for (int k = 0; k < 3; ++k) {
        o[k] = small(rng);
        u[k] = tiny(rng) + (k == iter % 3);
        w[k] = tiny(rng) + (k == (iter + 1) % 3);
      }
      auto plane_point = [&](int i, int j) {
        return P3{o[0] + i * u[0] + j * w[0], o[1] + i * u[1] + j * w[1], o[2] + i * u[2] + j * w[2]};
      };
      Tri p, q;
      for (Tri* t : {&p, &q})
        for (P3& v : t->v) v = plane_point(small(rng), small(rng));
      if (iter % 4 == 0) q.v[small(rng) % 3][small(rng) % 3] += tiny(rng);
      tally.check(p, q);
    }
    INFO("compared " << tally.compared << ", intersecting " << tally.intersecting);
    CHECK(tally.intersecting > tally.compared / 10);
    CHECK(tally.intersecting < tally.compared);
  }

  SECTION("points of one plane in doubles, nudged by ulps") {
    Tally tally;
    for (int iter = 0; iter < 20000 * scale(); ++iter) {
      Tri p, q;
      for (P3& v : p.v)
        for (double& x : v) x = 10.0 * unit(rng);
      for (P3& v : q.v) {
        const double s = bary(rng), t = bary(rng);
        for (int k = 0; k < 3; ++k)
          v[k] = nudge(p.v[0][k] + s * (p.v[1][k] - p.v[0][k]) + t * (p.v[2][k] - p.v[0][k]), ulps(rng));
      }
      if (iter % 3 == 0) q.v[0] = p.v[iter % 2];  // share a vertex position exactly
      tally.check(p, q);
    }
    INFO("compared " << tally.compared << ", intersecting " << tally.intersecting);
    CHECK(tally.intersecting > tally.compared / 10);
    CHECK(tally.intersecting < tally.compared);
  }

  SECTION("random doubles") {
    Tally tally;
    for (int iter = 0; iter < 20000 * scale(); ++iter) {
      Tri p, q;
      for (Tri* t : {&p, &q})
        for (P3& v : t->v)
          for (double& x : v) x = unit(rng);
      tally.check(p, q);
    }
    INFO("compared " << tally.compared << ", intersecting " << tally.intersecting);
    CHECK(tally.intersecting > tally.compared / 20);
  }

  SECTION("grid scaled by 0.1: near-degenerate, nothing exact") {
    Tally tally;
    for (int iter = 0; iter < 20000 * scale(); ++iter) {
      Tri p, q;
      for (Tri* t : {&p, &q})
        for (P3& v : t->v)
          for (double& x : v) x = 0.1 * small(rng) + 1000.0 * (iter % 2);
      tally.check(p, q);
    }
    INFO("compared " << tally.compared << ", intersecting " << tally.intersecting);
    CHECK(tally.intersecting > tally.compared / 10);
  }
}

TEST_CASE("oracle: faces_intersect_improperly against CGAL's shared-vertex/edge rules", "[oracle]") {
  // Faces drawn from a pool of 7 indexed points on a 3x3x3 grid: shared vertices and edges by
  // index are frequent, and so are distinct indices at the same position. The reference is the
  // rule CGAL's PMP::self_intersections applies, evaluated with CGAL's exact predicates.
  std::mt19937_64 rng(99);
  std::uniform_int_distribution<int> small(0, 2);
  std::uniform_int_distribution<uint32_t> pick(0, 6);
  long compared = 0, improper = 0, by_shared[4] = {0, 0, 0, 0};
  for (int iter = 0; iter < 40000 * scale(); ++iter) {
    std::vector<double> pos(7 * 3);
    for (double& x : pos) x = small(rng);
    uint32_t a[3], b[3];
    for (uint32_t& i : a) i = pick(rng);
    for (uint32_t& i : b) i = pick(rng);
    auto pt = [&](uint32_t i) { return Point(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]); };
    auto bad = [&](const uint32_t f[3]) {
      return f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || CGAL::collinear(pt(f[0]), pt(f[1]), pt(f[2]));
    };
    const bool ours_result = gravifix::faces_intersect_improperly(pos.data(), a, b);
    if (bad(a) || bad(b)) {
      REQUIRE_FALSE(ours_result);
      continue;
    }
    int shared = 0, ia = -1, ib = -1;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (a[i] == b[j]) {
          ++shared;
          ia = i;
          ib = j;
        }
    const K::Triangle_3 ta(pt(a[0]), pt(a[1]), pt(a[2])), tb(pt(b[0]), pt(b[1]), pt(b[2]));
    bool expected = false;
    if (shared == 0) {
      expected = CGAL::do_intersect(ta, tb);
    } else if (shared == 3) {
      expected = true;
    } else if (shared == 1) {
      const K::Segment_3 sa(pt(a[(ia + 1) % 3]), pt(a[(ia + 2) % 3]));
      const K::Segment_3 sb(pt(b[(ib + 1) % 3]), pt(b[(ib + 2) % 3]));
      expected = CGAL::do_intersect(ta, sb) || CGAL::do_intersect(tb, sa);
    } else {
      int oa = 0, ob = 0;
      while (a[oa] == b[0] || a[oa] == b[1] || a[oa] == b[2]) ++oa;
      while (b[ob] == a[0] || b[ob] == a[1] || b[ob] == a[2]) ++ob;
      const Point u = pt(a[(oa + 1) % 3]), v = pt(a[(oa + 2) % 3]);
      expected = CGAL::coplanar(u, v, pt(a[oa]), pt(b[ob])) &&
                 CGAL::coplanar_orientation(u, v, pt(a[oa]), pt(b[ob])) == CGAL::POSITIVE;
    }
    INFO("shared " << shared << " a " << a[0] << a[1] << a[2] << " b " << b[0] << b[1] << b[2]);
    REQUIRE(ours_result == expected);
    ++compared;
    improper += expected;
    ++by_shared[shared];
  }
  INFO("compared " << compared << ", improper " << improper << ", by shared count " << by_shared[0]
                   << "/" << by_shared[1] << "/" << by_shared[2] << "/" << by_shared[3]);
  CHECK(improper > compared / 10);
  CHECK(improper < compared);
  CHECK(by_shared[1] > 1000);
  CHECK(by_shared[2] > 1000);
}

namespace {

// A (n+1)^2 vertex grid with jittered positions, and the same mesh as a CGAL Surface_mesh.
gravifix::IndexedMesh jittered_grid(int n, std::mt19937_64& rng, bool integer) {
  std::uniform_int_distribution<int> ijitter(-2, 2);
  std::uniform_real_distribution<double> djitter(-0.9, 0.9);
  gravifix::IndexedMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      if (integer)
        m.positions.insert(m.positions.end(), {2.0 * i + ijitter(rng), 2.0 * j + ijitter(rng), double(ijitter(rng))});
      else
        m.positions.insert(m.positions.end(), {i + djitter(rng), j + djitter(rng), djitter(rng)});
    }
  auto id = [n](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

std::vector<std::pair<uint32_t, uint32_t>> cgal_self_intersections(const gravifix::IndexedMesh& m) {
  using Mesh = CGAL::Surface_mesh<Point>;
  Mesh sm;
  std::vector<Mesh::Vertex_index> vs;
  for (std::size_t v = 0; v < m.vertex_count(); ++v)
    vs.push_back(sm.add_vertex(Point(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2])));
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const Mesh::Face_index fi =
        sm.add_face(vs[m.triangles[3 * f]], vs[m.triangles[3 * f + 1]], vs[m.triangles[3 * f + 2]]);
    REQUIRE(static_cast<std::size_t>(fi) == f);  // face indices follow insertion order
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> found;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(found));
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (auto [a, b] : found) {
    auto ia = static_cast<uint32_t>(a), ib = static_cast<uint32_t>(b);
    if (ia == ib) continue;  // CGAL's marker for a degenerate face; we skip those faces
    out.emplace_back(std::min(ia, ib), std::max(ia, ib));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

TEST_CASE("oracle: find_self_intersections against PMP::self_intersections", "[oracle]") {
  std::mt19937_64 rng(77);
  long total_pairs = 0;
  for (int iter = 0; iter < 40 * scale(); ++iter) {
    const bool integer = iter % 2 == 0;
    gravifix::IndexedMesh m = jittered_grid(10, rng, integer);
    if (iter % 4 >= 2) {
      // Shuffle the face order: the BVH clusters then degenerate to single faces.
      for (std::size_t i = m.face_count() - 1; i > 0; --i) {
        const std::size_t j = std::uniform_int_distribution<std::size_t>(0, i)(rng);
        for (int k = 0; k < 3; ++k) std::swap(m.triangles[3 * i + k], m.triangles[3 * j + k]);
      }
    }
    const auto ours = gravifix::find_self_intersections(m);
    const auto expected = cgal_self_intersections(m);
    INFO("iteration " << iter << (integer ? " (integer lattice)" : " (random doubles)"));
    REQUIRE(ours.pairs == expected);
    CHECK(ours.candidate_pairs >= ours.pairs.size());
    total_pairs += static_cast<long>(expected.size());
  }
  INFO("intersecting pairs over all meshes: " << total_pairs);
  CHECK(total_pairs > 100);
}
