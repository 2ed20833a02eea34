// compare's metric: exact point-to-triangle distances through Embree's point query.
#include <catch2/catch.hpp>

#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "mesh/clean.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/surface_distance.hpp"
#include "pipeline/level_error.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "shared_data.hpp"
#include "test_util.hpp"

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

TEST_CASE("compare: a scan far from the origin (georeferenced coordinates) measures the same", "[compare]") {
  // UTM-like offsets: a float has a step of 0.25 at 4e6, far coarser than the surface's detail.
  // Offsets and grid are exactly representable, so the two meshes are the same up to translation.
  const double ox = 512 * 1024.0, oy = 4 * 1024 * 1024.0, oz = 256.0;
  gravifix::IndexedMesh a = grid(20, 0.0), b = grid(20, 0.0);
  for (std::size_t v = 0; v < b.vertex_count(); ++v) b.positions[3 * v + 2] = 0.001 * double((v * 7) % 5);  // bumps of 1-4 mm
  gravifix::IndexedMesh fa = a, fb = b;
  for (auto* m : {&fa, &fb})
    for (std::size_t v = 0; v < m->vertex_count(); ++v) {
      m->positions[3 * v] = m->positions[3 * v] / 64 + ox;
      m->positions[3 * v + 1] = m->positions[3 * v + 1] / 64 + oy;
      m->positions[3 * v + 2] += oz;
    }
  for (auto* m : {&a, &b})
    for (std::size_t v = 0; v < m->vertex_count(); ++v) m->positions[3 * v] /= 64, m->positions[3 * v + 1] /= 64;
  const auto near = gravifix::compare_surfaces(a, b);
  const auto far = gravifix::compare_surfaces(fa, fb);
  REQUIRE(near.hausdorff > 0.001);
  // Same distances up to the rounding of the translated samples (centroids), far below the bumps.
  CHECK(std::abs(far.hausdorff - near.hausdorff) < 1e-6 * near.hausdorff + 1e-9);
  CHECK(std::abs(far.a_to_b.mean - near.a_to_b.mean) < 1e-6 * near.a_to_b.mean + 1e-9);
  CHECK(std::abs(far.b_to_a.mean - near.b_to_a.mean) < 1e-6 * near.b_to_a.mean + 1e-9);
}

namespace {

// `m` with an unreferenced vertex 5 above its middle and a NaN vertex used by one extra face.
gravifix::IndexedMesh with_unreferenced_and_nan(gravifix::IndexedMesh m) {
  const auto n = static_cast<uint32_t>(m.vertex_count());
  m.positions.insert(m.positions.end(), {4.0, 4.0, 5.0});
  m.positions.insert(m.positions.end(), {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0});
  m.triangles.insert(m.triangles.end(), {0, 1, n + 1});
  return m;
}

}  // namespace

TEST_CASE("compare: huge and tiny scales measure the same (scaled exactly)", "[compare]") {
  // Scaling by a power of two is exact, so every distance scales exactly too. At 2^100 (~1e30)
  // Embree's float distance tests overflowed and culled every box: the level error was inf.
  gravifix::IndexedMesh a = grid(12, 0.0), b = grid(12, 0.0);
  for (std::size_t v = 0; v < b.vertex_count(); ++v) b.positions[3 * v + 2] = 0.125 * double((v * 7) % 5);
  const auto base = gravifix::compare_surfaces(a, b);
  REQUIRE(base.hausdorff > 0.1);
  for (int e : {100, -100}) {
    INFO("scaled by 2^" << e);
    gravifix::IndexedMesh sa = a, sb = b;
    for (double& x : sa.positions) x = std::ldexp(x, e);
    for (double& x : sb.positions) x = std::ldexp(x, e);
    const auto scaled = gravifix::compare_surfaces(sa, sb);
    CHECK(scaled.hausdorff == std::ldexp(base.hausdorff, e));
    CHECK(scaled.a_to_b.mean == Approx(std::ldexp(base.a_to_b.mean, e)).epsilon(1e-12));
    CHECK(scaled.b_to_a.mean == Approx(std::ldexp(base.b_to_a.mean, e)).epsilon(1e-12));
  }
}

TEST_CASE("compare: unreferenced vertices and faces at a NaN vertex are no part of the surface", "[compare]") {
  const auto a = grid(8, 0.0);
  const auto b = with_unreferenced_and_nan(a);
  for (const auto& c : {gravifix::compare_surfaces(a, b), gravifix::compare_surfaces(b, a)}) {
    // Vertices at 0, centroids within a few ulps (as for identical meshes); was 5 from the
    // unreferenced vertex, and NaN/inf from the NaN vertex.
    CHECK(c.hausdorff <= 1e-12);
    CHECK(c.a_to_b.mean <= 1e-12);
    CHECK(c.b_to_a.mean <= 1e-12);
    CHECK(c.diagonal_a == Approx(std::sqrt(128.0)));  // the box of the surface, not of (4, 4, 5)
    CHECK(c.a_to_b.samples == a.vertex_count() + a.face_count());
    CHECK(c.b_to_a.samples == a.vertex_count() + a.face_count());
  }
  const auto c = gravifix::compare_surfaces(a, b);
  REQUIRE(c.b_vertex_distance.size() == b.vertex_count());
  for (double d : c.b_vertex_distance) CHECK(d == 0.0);
  CHECK(gravifix::surface_face_count(b) == a.face_count());
  CHECK(gravifix::surface_diagonal(b) == Approx(std::sqrt(128.0)));
  // A mesh whose every face has a NaN corner has no surface: no samples, nothing within reach.
  gravifix::IndexedMesh nan_only;
  nan_only.positions = {0, 0, 0, 1, 0, 0, std::numeric_limits<double>::quiet_NaN(), 1, 0};
  nan_only.triangles = {0, 1, 2};
  CHECK(gravifix::surface_face_count(nan_only) == 0);
  const auto d = gravifix::compare_surfaces(a, nan_only);
  CHECK(d.b_to_a.samples == 0);
  CHECK(std::isinf(d.a_to_b.max));
}

TEST_CASE("level errors: unreferenced vertices and faces at a NaN vertex of the clean file are no samples", "[compare]") {
  gftest::TempDir dir;
  const auto level = grid(8, 0.0);
  const std::string clean = dir.file("clean.ply");
  gravifix::write_ply(clean, with_unreferenced_and_nan(level));
  const auto e = gravifix::measure_level_errors(clean, {&level}, dir.path().string());
  REQUIRE(e.size() == 1);
  CHECK(e[0].max <= 1e-12);
  CHECK(e[0].mean_clean_to_level <= 1e-12);
  CHECK(e[0].mean_level_to_clean <= 1e-12);
  CHECK(e[0].diagonal == Approx(std::sqrt(128.0)));
  CHECK(e[0].clean_samples == level.vertex_count() + level.face_count());
  // And the other way: the level's own unreferenced vertex and NaN face are no samples either.
  const auto level2 = with_unreferenced_and_nan(level);
  gravifix::write_ply(clean, level);
  const auto e2 = gravifix::measure_level_errors(clean, {&level2}, dir.path().string());
  CHECK(e2[0].max <= 1e-12);
  CHECK(e2[0].mean_level_to_clean <= 1e-12);
  CHECK(e2[0].level_samples == level.vertex_count() + level.face_count());
}

TEST_CASE("compare: the bunny against its clean (only unreferenced vertices dropped) is at distance 0", "[compare][real]") {
  const std::string path = gftest::shared_file("stanford_bunny/reconstruction/bun_zipper.ply");
  if (!gftest::shared_present(path)) return;
  const gravifix::PlyData in = gravifix::read_ply(path);
  const gravifix::CleanResult r = gravifix::clean_mesh(in.mesh, {});
  REQUIRE(r.mesh.face_count() == in.mesh.face_count());
  REQUIRE(r.mesh.vertex_count() + 1113 == in.mesh.vertex_count());
  const auto c = gravifix::compare_surfaces(in.mesh, r.mesh);
  // Was 0.00117 (0.47 % of the diagonal) from the unreferenced vertices; now the few ulps of the
  // face centroids that identical meshes give.
  CHECK(c.hausdorff <= 1e-12 * c.diagonal_a);
  CHECK(c.diagonal_a == Approx(gravifix::surface_diagonal(r.mesh)));
}

TEST_CASE("compare: a reused comparer gives compare_surfaces' results", "[compare]") {
  // The clean mesh's index and sample order built once, the queries on all cores in a fixed
  // reduction tree, B's vertices that are A's (b_in_a) taken as 0 without a search: the maxima,
  // sample counts and per-vertex distances must equal the one-shot comparison's bit for bit, the
  // means and rms up to the order of the sums.
  auto o = gravifix::scan_sample_options_for_faces(40000);
  o.defects = false;
  const gravifix::IndexedMesh a = gravifix::make_scan_sample(o);
  gravifix::IndexedMesh b = a;  // a coarser stand-in: every other face, and one moved vertex
  b.triangles.clear();
  for (std::size_t f = 0; f < a.face_count(); f += 2) b.triangles.insert(b.triangles.end(), &a.triangles[3 * f], &a.triangles[3 * f] + 3);
  b.positions[3 * 7 + 2] += 0.5;
  const auto with_nan = with_unreferenced_and_nan(grid(8, 0.0));
  gravifix::IndexedMesh nan_only;
  nan_only.positions = {0, 0, 0, 1, 0, 0, std::numeric_limits<double>::quiet_NaN(), 1, 0};
  nan_only.triangles = {0, 1, 2};
  const gravifix::IndexedMesh* pairs[][2] = {{&a, &b}, {&b, &a}, {&a, &a}, {&with_nan, &b}, {&a, &nan_only}, {&nan_only, &a}};
  for (const auto& p : pairs) {
    const gravifix::SurfaceComparison one = gravifix::compare_surfaces(*p[0], *p[1]);
    // B's vertex v is A's vertex v where the two share their vertex array (the moved one is not
    // at its A position and must be searched).
    std::vector<uint32_t> same(p[1]->vertex_count());
    for (std::size_t v = 0; v < same.size(); ++v) same[v] = uint32_t(v);
    const std::vector<uint32_t>* shared = p[0]->vertex_count() == p[1]->vertex_count() ? &same : nullptr;
    const gravifix::SurfaceComparer comparer(*p[0]);
    for (const std::vector<uint32_t>* b_in_a : {static_cast<const std::vector<uint32_t>*>(nullptr), shared}) {
      INFO((b_in_a ? "with" : "without") << " b_in_a");
      const gravifix::SurfaceComparison two = comparer.compare(*p[1], b_in_a);
      for (const auto& [x, y] : {std::pair{one.a_to_b, two.a_to_b}, std::pair{one.b_to_a, two.b_to_a}}) {
        CHECK(x.samples == y.samples);
        CHECK(gftest::same_bits(x.max, y.max));
        CHECK(x.mean == Approx(y.mean).epsilon(1e-12).margin(1e-300));
        CHECK(x.rms == Approx(y.rms).epsilon(1e-12).margin(1e-300));
      }
      CHECK(gftest::same_bits(one.hausdorff, two.hausdorff));
      CHECK(gftest::same_bits(one.diagonal_a, two.diagonal_a));
      CHECK(one.b_vertex_distance == two.b_vertex_distance);
    }
  }
}

TEST_CASE("compare: a comparer's figures are the same bits for any thread count", "[compare]") {
  auto o = gravifix::scan_sample_options_for_faces(60000);
  o.defects = false;
  const gravifix::IndexedMesh a = gravifix::make_scan_sample(o);
  gravifix::SimplifyOptions so;
  so.targets = {3000};
  const gravifix::SimplifyResult r = gravifix::simplify_mesh(a, so);
  REQUIRE(r.levels.size() == 1);
  std::vector<gravifix::SurfaceComparison> runs;
  for (int threads : {1, 2, 3}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const gravifix::SurfaceComparer comparer(a);
    runs.push_back(comparer.compare(r.levels[0].mesh, &r.levels[0].original_index));
  }
  REQUIRE(runs[0].hausdorff > 0);
  for (const auto& c : runs) {
    CHECK(gftest::same_bits(c.a_to_b.mean, runs[0].a_to_b.mean));
    CHECK(gftest::same_bits(c.b_to_a.mean, runs[0].b_to_a.mean));
    CHECK(gftest::same_bits(c.a_to_b.rms, runs[0].a_to_b.rms));
    CHECK(gftest::same_bits(c.hausdorff, runs[0].hausdorff));
  }
}

TEST_CASE("compare: above its centroid limit a comparer samples the input's vertices only", "[compare]") {
  const gravifix::IndexedMesh a = grid(10, 0.0), b = grid(10, 0.25);
  const gravifix::SurfaceComparer all(a), vertices(a, a.face_count() - 1);
  CHECK(all.centroids_sampled());
  CHECK(all.samples() == a.vertex_count() + a.face_count());
  CHECK_FALSE(vertices.centroids_sampled());
  const gravifix::SurfaceComparison c = vertices.compare(b);
  CHECK(c.a_to_b.samples == a.vertex_count());
  CHECK(c.a_to_b.mean == Approx(0.25));
  CHECK(c.b_to_a.samples == b.vertex_count() + b.face_count());
}

TEST_CASE("level errors: streamed in blocks, the same figures as compare_surfaces", "[compare]") {
  // The clean file read back block by block (the centroid grid and the block renumbering in
  // play): its maxima must equal the in-core comparison's bit for bit, its means up to the order
  // of the sums. With the faces in order each block's vertex ids span a short range (renumbered
  // by a table); shuffled, every block reaches across the file (sorted).
  gftest::TempDir dir;
  auto o = gravifix::scan_sample_options_for_faces(40000);
  o.defects = false;
  const gravifix::IndexedMesh sample = gravifix::make_scan_sample(o);
  gravifix::SimplifyOptions so;
  so.targets = {6000, 1500};
  const gravifix::SimplifyResult r = gravifix::simplify_mesh(sample, so);
  REQUIRE(r.levels.size() == 2);
  std::vector<gravifix::IndexedMesh> levels;
  for (const auto& l : r.levels) levels.push_back(l.mesh);
  // A level with holes (every third face of the first one dropped): its vertices are still clean
  // vertices, as measure_level_errors expects, but the clean surface is far from it in places.
  levels.push_back(levels[0]);
  levels.back().triangles.clear();
  for (std::size_t f = 0; f < levels[0].face_count(); ++f)
    if (f % 3) levels.back().triangles.insert(levels.back().triangles.end(), &levels[0].triangles[3 * f], &levels[0].triangles[3 * f] + 3);
  std::vector<const gravifix::IndexedMesh*> ptrs;
  for (const auto& l : levels) ptrs.push_back(&l);
  gravifix::IndexedMesh shuffled = sample;  // faces in a fixed pseudo-random order
  for (std::size_t f = shuffled.face_count(); f-- > 1;)
    std::swap_ranges(&shuffled.triangles[3 * f], &shuffled.triangles[3 * f] + 3, &shuffled.triangles[3 * ((f * 7919) % (f + 1))]);
  for (const gravifix::IndexedMesh* clean : {&sample, static_cast<const gravifix::IndexedMesh*>(&shuffled)}) {
    const std::string path = dir.file("clean.ply");
    gravifix::write_ply(path, *clean);
    const gravifix::IndexedMesh back = gravifix::read_ply(path).mesh;
    // Each level vertex's clean id (the shuffle moves faces only), and one off by one: a wrong id
    // is not at its vertex's position and must be searched, not taken as 0.
    std::vector<std::vector<uint32_t>> level_ids = {r.levels[0].original_index, r.levels[1].original_index, r.levels[0].original_index};
    for (uint32_t& id : level_ids[1]) id = id + 1 < sample.vertex_count() ? id + 1 : id;
    const std::vector<std::vector<uint32_t>>& ids = level_ids;  // const, as the nullptr beside it
    for (uint64_t block : {uint64_t(2500), uint64_t(1) << 20})
    for (const auto* clean_ids : {static_cast<const std::vector<std::vector<uint32_t>>*>(nullptr), &ids}) {
      INFO((clean == &sample ? "in order" : "shuffled") << ", blocks of " << block << " faces"
                                                        << (clean_ids ? ", with clean ids" : ""));
      const auto e = gravifix::measure_level_errors(path, ptrs, dir.path().string(), block, 1000000, clean_ids);
      REQUIRE(e.size() == levels.size());
      for (std::size_t l = 0; l < levels.size(); ++l) {
        const gravifix::SurfaceComparison c = gravifix::compare_surfaces(back, levels[l]);
        CHECK(gftest::same_bits(e[l].max, c.hausdorff));
        CHECK(e[l].mean_clean_to_level == Approx(c.a_to_b.mean).epsilon(1e-12));
        CHECK(e[l].mean_level_to_clean == Approx(c.b_to_a.mean).epsilon(1e-12));
        CHECK(e[l].clean_samples == c.a_to_b.samples);
        CHECK(e[l].level_samples == c.b_to_a.samples);
        CHECK(gftest::same_bits(e[l].diagonal, c.diagonal_a));
      }
      CHECK(e[2].max > 2 * e[0].max);  // the holes are seen
    }
  }
}
