// compare's metric: exact point-to-triangle distances through Embree's point query.
#include <catch2/catch.hpp>

#include "mesh/scan_sample.hpp"
#include "mesh/surface_distance.hpp"

namespace {

// A flat n x n grid of unit cells at height z, alternating diagonals.
gravifix::IndexedMesh grid(int n, double z) {
  gravifix::IndexedMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.positions.insert(m.positions.end(), {double(i), double(j), z});
  auto id = [n](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if ((i + j) % 2) {
        m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i, j + 1)});
        m.triangles.insert(m.triangles.end(), {id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  return m;
}

}  // namespace

TEST_CASE("compare: identical meshes are at distance zero", "[compare]") {
  auto o = gravifix::ScanSampleOptions{};
  o.rows = 30, o.cols = 60, o.defects = false;
  const auto m = gravifix::make_scan_sample(o);
  const auto c = gravifix::compare_surfaces(m, m);
  // Vertices are exactly on the other surface; face centroids are up to rounding of the
  // projection (a few ulps of the coordinates).
  CHECK(c.hausdorff <= 1e-12 * c.diagonal_a);
  CHECK(c.a_to_b.samples == m.vertex_count() + m.face_count());
  for (double d : c.b_vertex_distance) CHECK(d == 0.0);
}

TEST_CASE("compare: a plane offset by a known amount", "[compare]") {
  const auto a = grid(8, 0.0), b = grid(8, 0.375);
  const auto c = gravifix::compare_surfaces(a, b);
  CHECK(c.hausdorff == Approx(0.375).epsilon(1e-12));
  CHECK(c.a_to_b.mean == Approx(0.375).epsilon(1e-12));
  CHECK(c.b_to_a.rms == Approx(0.375).epsilon(1e-12));
  CHECK(c.a_to_b.max == Approx(0.375).epsilon(1e-12));
  CHECK(c.diagonal_a == Approx(std::sqrt(128.0)));
}

TEST_CASE("compare: distance to a triangle's edge and corner regions", "[compare]") {
  gravifix::IndexedMesh t;
  t.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  t.triangles = {0, 1, 2};
  const auto d = gravifix::distances_to_surface(t, {0.25, 0.25, 2.0,  // above the face
                                                    -3.0, 0.0, 4.0,   // corner region of (0,0,0)
                                                    0.5, -1.0, 0.0,   // edge region of (0,0)-(1,0)
                                                    1.0, 1.0, 0.0});  // edge region of the hypotenuse
  CHECK(d[0] == Approx(2.0));
  CHECK(d[1] == Approx(5.0));
  CHECK(d[2] == Approx(1.0));
  CHECK(d[3] == Approx(std::sqrt(0.5)));
}
