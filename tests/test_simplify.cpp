// Tests for src/simplify/qem_simplify: small hand-built meshes with exact expectations (flat grid,
// subdivided cube, grid with a hole, locked vertex, tetrahedron) and properties of the levels of
// a generated scan-like sherd (manifold, intersection-free, original positions and colours,
// nested, on target, deterministic).
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <array>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <map>
#include <set>
#include <vector>

#include "mesh/diagnose.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/guarded_simplify.hpp"
#include "simplify/intersection_guard.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/ply_reader.hpp"
#include "test_meshes.hpp"
#include "shared_data.hpp"
#include "test_util.hpp"

using gravifix::IndexedMesh;
using gravifix::simplify_mesh;
using gravifix::SimplifyOptions;
using gravifix::SimplifyOrder;
using gravifix::SimplifyResult;

namespace {

/// An n x n cell grid in the z = 0 plane, 2 counter-clockwise triangles per cell, vertex (i, j)
/// numbered j * (n + 1) + i; cells for which `skip(i, j)` holds are left out, and vertices no face
/// uses are then dropped (the others keep their order).
template <class Skip>
IndexedMesh grid(uint32_t n, Skip skip) {
  IndexedMesh full;
  for (uint32_t j = 0; j <= n; ++j)
    for (uint32_t i = 0; i <= n; ++i) {
      full.positions.insert(full.positions.end(), {double(i), double(j), 0.0});
      full.colors.insert(full.colors.end(), {uint8_t(i), uint8_t(j), uint8_t(7), uint8_t(255)});
    }
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      if (skip(i, j)) continue;
      const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      full.triangles.insert(full.triangles.end(), {a, b, c, a, c, d});
    }
  std::vector<uint32_t> id(full.vertex_count(), UINT32_MAX);
  for (uint32_t v : full.triangles) id[v] = 0;
  IndexedMesh m;
  for (std::size_t v = 0; v < id.size(); ++v) {
    if (id[v] == UINT32_MAX) continue;
    id[v] = static_cast<uint32_t>(m.vertex_count());
    m.positions.insert(m.positions.end(), &full.positions[3 * v], &full.positions[3 * v + 3]);
    m.colors.insert(m.colors.end(), &full.colors[4 * v], &full.colors[4 * v + 4]);
  }
  for (uint32_t v : full.triangles) m.triangles.push_back(id[v]);
  return m;
}
IndexedMesh grid(uint32_t n) {
  return grid(n, [](uint32_t, uint32_t) { return false; });
}

/// The surface of [0, n]^3 with n x n cells per side, outward-facing triangles.
IndexedMesh cube(uint32_t n) {
  IndexedMesh m;
  std::map<std::array<uint32_t, 3>, uint32_t> ids;
  auto vid = [&](std::array<uint32_t, 3> p) {
    auto [it, fresh] = ids.emplace(p, static_cast<uint32_t>(m.vertex_count()));
    if (fresh) m.positions.insert(m.positions.end(), {double(p[0]), double(p[1]), double(p[2])});
    return it->second;
  };
  // For each axis and side, the two in-face axes ordered so that (e1 x e2) points outward.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      int e1 = (axis + 1) % 3, e2 = (axis + 2) % 3;
      if (side == 0) std::swap(e1, e2);
      for (uint32_t s = 0; s < n; ++s)
        for (uint32_t t = 0; t < n; ++t) {
          auto at = [&](uint32_t ds, uint32_t dt) {
            std::array<uint32_t, 3> p{};
            p[axis] = side ? n : 0;
            p[e1] = s + ds;
            p[e2] = t + dt;
            return vid(p);
          };
          const uint32_t a = at(0, 0), b = at(1, 0), c = at(1, 1), d = at(0, 1);
          m.triangles.insert(m.triangles.end(), {a, b, c, a, c, d});
        }
    }
  return m;
}

IndexedMesh tetrahedron() {
  IndexedMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  return m;
}

/// Vertices on edges with one face.
std::set<uint32_t> boundary_vertices(const IndexedMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (std::size_t f = 0; f < m.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = m.triangles[3 * f + k], b = m.triangles[3 * f + (k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  std::set<uint32_t> out;
  for (const auto& [e, n] : edges)
    if (n == 1) out.insert({e.first, e.second});
  return out;
}

void check_clean(const IndexedMesh& m, uint64_t loops) {
  const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(m);
  CHECK(d.nonmanifold_edges == 0);
  CHECK(d.nonmanifold_vertices == 0);
  CHECK(d.inconsistent_edges == 0);
  CHECK(d.degenerate_faces == 0);
  CHECK(d.duplicate_faces == 0);
  CHECK(d.unreferenced_vertices == 0);
  CHECK(d.boundary_loops == loops);
}

/// Every level's vertices are exact copies of the input vertices named by original_index.
void check_provenance(const IndexedMesh& in, const gravifix::SimplifyLevel& level) {
  REQUIRE(level.original_index.size() == level.mesh.vertex_count());
  bool same = true;
  for (std::size_t i = 0; i < level.original_index.size(); ++i) {
    const std::size_t o = level.original_index[i];
    same = same && std::memcmp(&level.mesh.positions[3 * i], &in.positions[3 * o], 3 * sizeof(double)) == 0;
    if (in.has_colors()) same = same && std::memcmp(&level.mesh.colors[4 * i], &in.colors[4 * o], 4) == 0;
  }
  CHECK(same);
  CHECK(std::is_sorted(level.original_index.begin(), level.original_index.end()));
}

/// Every test runs both collapse orders, the pass order also with every pass parallel (what
/// meshes of 65536 vertices and more get), so its chunk and round logic is reached on small
/// meshes too.
const char* any_mode(SimplifyOptions& o) {
  const int mode = GENERATE(0, 1, 2);
  o.order = mode == 1 ? SimplifyOrder::greedy : SimplifyOrder::passes;
  if (mode == 2) o.parallel_from_vertices = 0;
  return mode == 0 ? "passes" : mode == 1 ? "greedy" : "passes, all parallel";
}

}  // namespace

TEST_CASE("a flat grid collapses to few vertices with zero error", "[simplify]") {
  const IndexedMesh m = grid(16);
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {100, 4};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 2);
  CHECK(r.levels[0].reached);
  CHECK(r.levels[0].vertices == 100);
  const auto& last = r.levels[1];
  INFO("vertices " << last.vertices << " faces " << last.faces);
  // Down to the two triangles of the square, every collapse exactly free (straight boundary
  // edges carry constraint planes that contain them).
  CHECK(last.reached);
  CHECK(last.vertices == 4);
  CHECK(last.faces == 2);
  CHECK(last.max_error == 0.0);
  check_clean(last.mesh, 1);
  check_provenance(m, last);
  // The four corners cannot move without error, so they survive.
  for (uint32_t corner : {0u, 16u, 17u * 16u, 17u * 17u - 1u})
    CHECK(std::binary_search(last.original_index.begin(), last.original_index.end(), corner));
}

TEST_CASE("a subdivided cube keeps its 8 corners", "[simplify]") {
  const IndexedMesh m = cube(6);
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {8};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 1);
  const auto& level = r.levels[0];
  INFO("vertices " << level.vertices);
  CHECK(level.reached);
  CHECK(level.vertices == 8);
  CHECK(level.faces == 12);
  check_clean(level.mesh, 0);
  for (std::size_t i = 0; i < level.mesh.vertex_count(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double c = level.mesh.positions[3 * i + k];
      CHECK((c == 0.0 || c == 6.0));
    }
}

TEST_CASE("a grid with a hole keeps the hole's loop", "[simplify]") {
  // A 4 x 4 cell hole in a 20 x 20 grid, lifted into a gentle bump so the quadrics are not all 0.
  IndexedMesh m = grid(20, [](uint32_t i, uint32_t j) { return i >= 8 && i < 12 && j >= 8 && j < 12; });
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const double x = m.positions[3 * v] - 10, y = m.positions[3 * v + 1] - 10;
    m.positions[3 * v + 2] = 0.02 * (x * x + y * y);
  }
  const std::set<uint32_t> input_boundary = boundary_vertices(m);
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {200, 60};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 2);
  for (const auto& level : r.levels) {
    CHECK(level.reached);
    check_clean(level.mesh, 2);
    check_provenance(m, level);
    // Boundary vertices stay boundary vertices and no new ones appear: the outline only loses
    // vertices along itself.
    const std::set<uint32_t> out = boundary_vertices(level.mesh);
    for (uint32_t b : out) CHECK(input_boundary.count(level.original_index[b]) == 1);
    for (std::size_t i = 0; i < level.original_index.size(); ++i)
      if (input_boundary.count(level.original_index[i])) CHECK(out.count(static_cast<uint32_t>(i)) == 1);
  }
  // The hole's 4 corners carry the largest boundary-constraint error, so they stay.
  const auto& idx = r.levels[1].original_index;
  auto vid_of = [&](double x, double y) {
    for (std::size_t v = 0; v < m.vertex_count(); ++v)
      if (m.positions[3 * v] == x && m.positions[3 * v + 1] == y) return static_cast<uint32_t>(v);
    return UINT32_MAX;
  };
  for (auto [x, y] : {std::pair{8.0, 8.0}, {12.0, 8.0}, {12.0, 12.0}, {8.0, 12.0}})
    CHECK(std::binary_search(idx.begin(), idx.end(), vid_of(x, y)));
}

TEST_CASE("a locked vertex never disappears", "[simplify]") {
  const IndexedMesh m = grid(10);
  std::vector<uint8_t> locked(m.vertex_count(), 0);
  const uint32_t centre = 5 * 11 + 5, edge = 3;  // an interior vertex and a boundary vertex
  locked[centre] = locked[edge] = 1;
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {50, 6};
  o.locked = &locked;
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 2);
  for (const auto& level : r.levels) {
    CHECK(std::binary_search(level.original_index.begin(), level.original_index.end(), centre));
    CHECK(std::binary_search(level.original_index.begin(), level.original_index.end(), edge));
    check_clean(level.mesh, 1);
  }
  CHECK(r.rejections.locked > 0);
}

TEST_CASE("a target above the referenced vertices is met without collapsing anything", "[simplify]") {
  // 81 referenced vertices and 20 that no face uses: the target 90 is below the vertex count, so
  // it is kept, but already met before the first collapse.
  IndexedMesh m = grid(8);
  for (int i = 0; i < 20; ++i) m.positions.insert(m.positions.end(), {0.5, 0.5, 1.0 + i});
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {90};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 1);
  CHECK(r.levels[0].reached);
  CHECK(r.levels[0].vertices == 81);
  CHECK(r.levels[0].faces == m.face_count());
  CHECK(r.collapses == 0);
}

TEST_CASE("a tetrahedron cannot be collapsed further", "[simplify]") {
  const IndexedMesh m = tetrahedron();
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {3, 2, 10};  // 10 >= 4 vertices: skipped
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 2);
  for (const auto& level : r.levels) {
    CHECK_FALSE(level.reached);
    CHECK(level.vertices == 4);
    CHECK(level.faces == 4);
    check_clean(level.mesh, 0);
  }
  CHECK(r.levels[0].target == 3);
  CHECK(r.collapses == 0);
  CHECK(r.rejections.link > 0);
}

TEST_CASE("a sphere made of needles (UV rings, 1:40 triangles) reaches its target", "[simplify]") {
  // Every face is a needle below min_triangle_quality. Judged face by face ("no moved face may
  // end worse"), nearly every collapse was rejected and this stalled at 13,725 of 16,502 vertices.
  const uint32_t segments = 1500, rings = 12;
  IndexedMesh m;
  m.positions = {0, 0, 1};
  for (uint32_t r = 1; r < rings; ++r)
    for (uint32_t s = 0; s < segments; ++s) {
      const double th = std::numbers::pi * r / rings, ph = 2 * std::numbers::pi * s / segments;
      m.positions.insert(m.positions.end(), {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  m.positions.insert(m.positions.end(), {0, 0, -1});
  auto id = [&](uint32_t r, uint32_t s) { return 1 + (r - 1) * segments + s % segments; };
  const uint32_t south = static_cast<uint32_t>(m.vertex_count() - 1);
  for (uint32_t s = 0; s < segments; ++s) {
    m.triangles.insert(m.triangles.end(), {0u, id(1, s), id(1, s + 1)});
    m.triangles.insert(m.triangles.end(), {south, id(rings - 1, s + 1), id(rings - 1, s)});
  }
  for (uint32_t r = 1; r + 1 < rings; ++r)
    for (uint32_t s = 0; s < segments; ++s) {
      m.triangles.insert(m.triangles.end(), {id(r, s), id(r + 1, s), id(r, s + 1)});
      m.triangles.insert(m.triangles.end(), {id(r, s + 1), id(r + 1, s), id(r + 1, s + 1)});
    }
  check_clean(m, 0);
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {2000};
  const auto r = gravifix::simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 1);
  CHECK(r.levels[0].reached);
  CHECK(r.levels[0].vertices == 2000);
  check_clean(r.levels[0].mesh, 0);
  CHECK(gravifix::find_self_intersections(r.levels[0].mesh).pairs.empty());
  check_provenance(m, r.levels[0]);
}

TEST_CASE("scan sample levels are clean, nested, exact and deterministic", "[simplify]") {
  gravifix::ScanSampleOptions so = gravifix::scan_sample_options_for_faces(40000);
  so.defects = false;
  const IndexedMesh m = gravifix::make_scan_sample(so);
  const gravifix::MeshDiagnosis din = gravifix::diagnose_mesh(m);
  REQUIRE(din.nonmanifold_edges == 0);
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {10000, 5000};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 2);
  for (const auto& level : r.levels) {
    INFO("target " << level.target << " vertices " << level.vertices);
    CHECK(level.reached);
    CHECK(level.vertices >= level.target * 995 / 1000);
    CHECK(level.vertices <= level.target * 1005 / 1000);
    check_clean(level.mesh, din.boundary_loops);
    check_provenance(m, level);
    const auto si = gravifix::find_self_intersections(level.mesh);
    CHECK(si.pairs.size() == 0);
  }
  CHECK(std::includes(r.levels[0].original_index.begin(), r.levels[0].original_index.end(),
                      r.levels[1].original_index.begin(), r.levels[1].original_index.end()));
  CHECK(r.levels[0].max_error <= r.levels[1].max_error);

  const SimplifyResult again = simplify_mesh(m, o);
  REQUIRE(again.levels.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(again.levels[i].original_index == r.levels[i].original_index);
    CHECK(again.levels[i].mesh.triangles == r.levels[i].mesh.triangles);
    CHECK(again.levels[i].mesh.positions == r.levels[i].mesh.positions);
    CHECK(again.levels[i].mesh.colors == r.levels[i].mesh.colors);
  }
}

TEST_CASE("a 150K-vertex scan sample simplifies on all cores to clean nested levels", "[simplify]") {
  gravifix::ScanSampleOptions so = gravifix::scan_sample_options_for_faces(300000);
  so.defects = false;
  const IndexedMesh m = gravifix::make_scan_sample(so);
  REQUIRE(m.vertex_count() >= SimplifyOptions{}.parallel_from_vertices);
  const gravifix::MeshDiagnosis din = gravifix::diagnose_mesh(m);
  REQUIRE(din.nonmanifold_edges == 0);
  REQUIRE(din.boundary_loops >= 3);
  SimplifyOptions o;
  o.targets = {50000, 10000, 2000};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 3);
  for (const auto& level : r.levels) {
    INFO("target " << level.target << " vertices " << level.vertices);
    CHECK(level.reached);
    CHECK(level.vertices == level.target);
    check_clean(level.mesh, din.boundary_loops);
    check_provenance(m, level);
    CHECK(gravifix::find_self_intersections(level.mesh).pairs.empty());
  }
  for (std::size_t k = 0; k + 1 < r.levels.size(); ++k)
    CHECK(std::includes(r.levels[k].original_index.begin(), r.levels[k].original_index.end(),
                        r.levels[k + 1].original_index.begin(), r.levels[k + 1].original_index.end()));
  // Against the serial pass order on the same input: the same quality within a few per cent.
  SimplifyOptions serial = o;
  serial.parallel_from_vertices = UINT64_MAX;
  const SimplifyResult s = simplify_mesh(m, serial);
  REQUIRE(s.levels.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto cp = gravifix::compare_surfaces(m, r.levels[k].mesh);
    const auto cs = gravifix::compare_surfaces(m, s.levels[k].mesh);
    INFO("target " << r.levels[k].target << " hausdorff parallel " << cp.hausdorff << " serial " << cs.hausdorff
                   << " mean " << cp.a_to_b.mean << " / " << cs.a_to_b.mean);
    CHECK(cp.hausdorff <= 1.25 * cs.hausdorff);
    CHECK(cp.a_to_b.mean <= 1.05 * cs.a_to_b.mean);
  }
}

TEST_CASE("the Stanford bunny simplifies to clean nested levels", "[simplify]") {
  const std::string path = gftest::shared_file("stanford_bunny/reconstruction/bun_zipper.ply");
  if (!gftest::shared_present(path)) return;
  // 35947 vertices (1113 unreferenced), 69451 faces, 5 holes; manifold and intersection-free.
  const IndexedMesh m = gravifix::read_ply(path).mesh;
  const gravifix::MeshDiagnosis din = gravifix::diagnose_mesh(m);
  REQUIRE(din.nonmanifold_edges == 0);
  REQUIRE(din.nonmanifold_vertices == 0);
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = {10000, 2000};
  const SimplifyResult r = simplify_mesh(m, o);
  REQUIRE(r.levels.size() == 2);
  for (const auto& level : r.levels) {
    INFO("target " << level.target);
    CHECK(level.reached);
    CHECK(level.vertices == level.target);
    check_clean(level.mesh, din.boundary_loops);
    check_provenance(m, level);
    CHECK(gravifix::find_self_intersections(level.mesh).pairs.empty());
  }
  CHECK(std::includes(r.levels[0].original_index.begin(), r.levels[0].original_index.end(),
                      r.levels[1].original_index.begin(), r.levels[1].original_index.end()));
  // Max error at 10K vertices (symmetric Hausdorff, % of the diagonal, against the faces' vertices
  // only: the file's 1113 unreferenced vertices are no surface) at most meshoptimizer 0.18's 0.1140 %
  // (docs/benchmarks.md). Measured 0.0817 % (passes) and 0.0812 % (greedy); 0.1232 % with G&H's
  // summed cost, a scan bump's tip.
  IndexedMesh used;
  std::vector<uint32_t> id(m.vertex_count(), UINT32_MAX);
  for (uint32_t v : m.triangles) id[v] = 0;
  for (std::size_t v = 0; v < id.size(); ++v)
    if (id[v] == 0) {
      id[v] = static_cast<uint32_t>(used.vertex_count());
      used.positions.insert(used.positions.end(), &m.positions[3 * v], &m.positions[3 * v + 3]);
    }
  for (uint32_t v : m.triangles) used.triangles.push_back(id[v]);
  const gravifix::SurfaceComparison c = gravifix::compare_surfaces(used, r.levels[0].mesh);
  CHECK(100 * c.hausdorff / c.diagonal_a <= 0.1140);
}

namespace {

std::vector<uint64_t> plate_targets(const IndexedMesh& m) {
  const uint64_t v = m.vertex_count();
  return {v / 4, v / 10, v / 30, v / 100};
}

}  // namespace

TEST_CASE("a thin plate: the unguarded sequence crosses its sides, simplify_guarded does not", "[simplify][guard]") {
  const IndexedMesh m = gravifix::make_thin_plate(100, 0.004, 8);
  REQUIRE(gravifix::diagnose_mesh(m).nonmanifold_edges == 0);
  REQUIRE(gravifix::find_self_intersections(m).pairs.empty());
  SimplifyOptions o;
  INFO("mode " << any_mode(o));
  o.targets = plate_targets(m);
  uint64_t crossings = 0;
  for (const auto& level : simplify_mesh(m, o).levels) crossings += gravifix::find_self_intersections(level.mesh).pairs.size();
  CHECK(crossings > 0);  // what the guard is for: without it the levels need the clean loop's repair

  const SimplifyResult r = gravifix::simplify_guarded(m, o);
  REQUIRE(r.levels.size() == o.targets.size());
  CHECK(r.guarded_faces > 0);
  CHECK(r.rejections.intersection > 0);
  for (std::size_t i = 0; i < r.levels.size(); ++i) {
    const auto& level = r.levels[i];
    INFO("target " << level.target);
    CHECK(level.reached);
    CHECK(level.vertices == level.target);
    check_clean(level.mesh, 0);
    check_provenance(m, level);
    CHECK(level.intersecting_pairs == 0);
    CHECK(gravifix::find_self_intersections(level.mesh).pairs.empty());
    if (i > 0)
      CHECK(std::includes(r.levels[i - 1].original_index.begin(), r.levels[i - 1].original_index.end(),
                          level.original_index.begin(), level.original_index.end()));
  }
}

TEST_CASE("the guard rejects nothing where nothing would cross: same levels with every face watched",
          "[simplify][guard]") {
  // Serial orders only: a parallel pass leaves watched collapses to its serial part, which
  // changes the order (not the validity) of the collapses.
  const IndexedMesh m = cube(12);
  SimplifyOptions o;
  o.order = GENERATE(SimplifyOrder::passes, SimplifyOrder::greedy);
  o.targets = {400, 100, 30};
  const SimplifyResult plain = simplify_mesh(m, o);
  const std::vector<uint8_t> all(m.face_count(), 1);
  o.watch = &all;
  const SimplifyResult watched = simplify_mesh(m, o);
  CHECK(watched.guarded_faces == m.face_count());
  CHECK(watched.rejections.intersection == 0);
  REQUIRE(watched.levels.size() == plain.levels.size());
  for (std::size_t i = 0; i < plain.levels.size(); ++i) {
    CHECK(watched.levels[i].mesh.triangles == plain.levels[i].mesh.triangles);
    CHECK(watched.levels[i].original_index == plain.levels[i].original_index);
  }
}

TEST_CASE("the guard's exact test: a moved face that would cut another is caught, one above it is not",
          "[simplify][guard]") {
  // Vertices: a lower face L (0, 1, 2) in z = 0; an upper face F (3, 4, 5) in z = 1 whose corner 3
  // is to be replaced by vertex 6 (below L, so F would cut through it) or by vertex 7 (above L).
  const std::vector<double> X = {-1, -1, 0, 3, -1, 0, -1, 3, 0,  0, 0, 1, 1, 0, 1, 0, 1, 1,
                                 0.3, 0.3, -0.5, 0.3, 0.3, 0.5};
  const std::vector<uint32_t> T = {0, 1, 2, 3, 4, 5};
  const std::vector<uint8_t> alive = {1, 1}, watch = {1, 1};
  gravifix::IntersectionGuard g;
  g.build(X.data(), T.data(), alive.data(), 2, watch.data());
  REQUIRE(g.active());
  CHECK(g.watched_faces() == 2);
  const uint32_t moved[1] = {1};
  CHECK(g.crosses(moved, 1, 3, 6, moved, 1));
  CHECK_FALSE(g.crosses(moved, 1, 3, 7, moved, 1));
  // Faces in `skip` are not tested against: with L skipped the cut is not seen.
  const uint32_t both[2] = {0, 1};
  CHECK_FALSE(g.crosses(moved, 1, 3, 6, both, 2));

  // The same with 300 tiny watched faces far away: the grid's cells shrink to their size, so L
  // spans thousands of cells (kept aside as a large face) and the moved face's box as many (the
  // query walks the watched faces instead of the cells). Same answers.
  std::vector<double> X2 = X;
  std::vector<uint32_t> T2 = T;
  for (uint32_t i = 0; i < 300; ++i) {
    const uint32_t b = static_cast<uint32_t>(X2.size() / 3);
    const double x = 10 + 0.05 * i;
    X2.insert(X2.end(), {x, 10, 0, x + 0.01, 10, 0, x, 10.01, 0});
    T2.insert(T2.end(), {b, b + 1, b + 2});
  }
  const std::vector<uint8_t> alive2(T2.size() / 3, 1), watch2(T2.size() / 3, 1);
  gravifix::IntersectionGuard g2;
  g2.build(X2.data(), T2.data(), alive2.data(), static_cast<uint32_t>(T2.size() / 3), watch2.data());
  CHECK(g2.watched_faces() == 302);
  CHECK(g2.crosses(moved, 1, 3, 6, moved, 1));
  CHECK_FALSE(g2.crosses(moved, 1, 3, 7, moved, 1));
  CHECK_FALSE(g2.crosses(moved, 1, 3, 6, both, 2));
}
