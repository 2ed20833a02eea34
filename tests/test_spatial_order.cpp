// Tests for src/mesh/spatial_order and the simplifier's independence of the input's order:
// a shuffled copy (sample/mesh_variants) numbers the same surface another way, and must give the
// same canonical numbering and the same levels once mapped back to positions.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "mesh/clean.hpp"
#include "sample/scan_sample.hpp"
#include "sample/mesh_variants.hpp"
#include "simplify/qem_simplify.hpp"
#include "mesh/spatial_order.hpp"
#include "stream/ply_reader.hpp"
#include "test_util.hpp"

using gravifix::IndexedMesh;

namespace {

using Point = std::array<double, 3>;
using Face = std::array<Point, 3>;

Point point(const IndexedMesh& m, uint32_t v) {
  return {m.positions[3 * std::size_t(v)], m.positions[3 * std::size_t(v) + 1], m.positions[3 * std::size_t(v) + 2]};
}

/// A mesh as the sorted list of its vertex positions and of its faces as position triples, each
/// rotated to start at its smallest position: what stays when the numbering is forgotten.
struct Shape {
  std::vector<Point> vertices;
  std::vector<Face> faces;
  bool operator==(const Shape&) const = default;
};

Shape shape_of(const IndexedMesh& m) {
  Shape s;
  for (uint32_t v = 0; v < m.vertex_count(); ++v) s.vertices.push_back(point(m, v));
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    Face t{point(m, m.triangles[3 * f]), point(m, m.triangles[3 * f + 1]), point(m, m.triangles[3 * f + 2])};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    s.faces.push_back(t);
  }
  std::sort(s.vertices.begin(), s.vertices.end());
  std::sort(s.faces.begin(), s.faces.end());
  return s;
}

IndexedMesh small_sample(uint64_t faces) {
  gravifix::ScanSampleOptions so = gravifix::scan_sample_options_for_faces(faces);
  so.defects = false;
  return gravifix::make_scan_sample(so);
}

/// Simplifies `m` and a shuffled copy of it and checks the levels are the same surface: the same
/// original vertices (by position), the same faces, the same recorded error and collapse count.
void check_same_levels(const IndexedMesh& m, gravifix::SimplifyOptions o) {
  const IndexedMesh s = gravifix::shuffled_copy(m, 7);
  const gravifix::SimplifyResult a = gravifix::simplify_mesh(m, o);
  const gravifix::SimplifyResult b = gravifix::simplify_mesh(s, o);
  REQUIRE(a.levels.size() == o.targets.size());
  REQUIRE(b.levels.size() == a.levels.size());
  for (std::size_t k = 0; k < a.levels.size(); ++k) {
    INFO("target " << a.levels[k].target);
    const auto& la = a.levels[k];
    const auto& lb = b.levels[k];
    CHECK(la.vertices == lb.vertices);
    CHECK(la.faces == lb.faces);
    CHECK(la.collapses == lb.collapses);
    CHECK(gftest::same_bits(la.max_error, lb.max_error));
    CHECK(shape_of(la.mesh) == shape_of(lb.mesh));
    // Each level still names the vertices of its own input.
    for (std::size_t i = 0; i < lb.original_index.size(); ++i)
      REQUIRE(point(lb.mesh, uint32_t(i)) == point(s, lb.original_index[i]));
  }
}

}  // namespace

TEST_CASE("spatial order: a function of the positions, unused vertices last", "[simplify][order]") {
  const IndexedMesh m = small_sample(20000);
  const IndexedMesh s = gravifix::shuffled_copy(m, 3);
  std::vector<uint8_t> used_m(m.vertex_count(), 1), used_s(s.vertex_count(), 1);
  const auto om = gravifix::spatial_vertex_order(m.positions.data(), m.vertex_count(), used_m.data());
  const auto os = gravifix::spatial_vertex_order(s.positions.data(), s.vertex_count(), used_s.data());
  REQUIRE(om.size() == os.size());
  bool same = true;
  for (std::size_t i = 0; i < om.size(); ++i) same = same && point(m, om[i]) == point(s, os[i]);
  CHECK(same);
  // Consecutive ids are near each other: a tenth of the mean step of the shuffled file's order.
  auto mean_step = [](const IndexedMesh& mesh, const std::vector<uint32_t>& order) {
    double sum = 0;
    for (std::size_t i = 1; i < order.size(); ++i) {
      const Point a = point(mesh, order[i - 1]), b = point(mesh, order[i]);
      sum += std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    }
    return sum / double(order.size() - 1);
  };
  std::vector<uint32_t> file_order(s.vertex_count());
  for (uint32_t v = 0; v < file_order.size(); ++v) file_order[v] = v;
  INFO("mean step: spatial " << mean_step(m, om) << ", shuffled file " << mean_step(s, file_order));
  CHECK(mean_step(m, om) < 0.1 * mean_step(s, file_order));

  used_m[5] = 0;
  used_m[9] = 0;
  const auto ou = gravifix::spatial_vertex_order(m.positions.data(), m.vertex_count(), used_m.data());
  CHECK(ou[ou.size() - 2] == 5);
  CHECK(ou[ou.size() - 1] == 9);
}

TEST_CASE("canonical face order: faces rotated to their smallest id and sorted, orientation kept", "[simplify][order]") {
  // Two faces of a square, given in the wrong order and rotated.
  const std::vector<uint32_t> T = {3, 1, 2, 2, 0, 1};
  const std::vector<uint32_t> rank = {0, 1, 2, 3};
  std::vector<uint32_t> out;
  const auto order = gravifix::canonical_face_order(T.data(), 2, rank, out);
  CHECK(order == std::vector<uint32_t>{1, 0});
  CHECK(out == std::vector<uint32_t>{0, 1, 2, 1, 2, 3});
}

TEST_CASE("simplify: a shuffled copy gives the same levels up to the renumbering", "[simplify][order]") {
  gravifix::SimplifyOptions o;
  const int mode = GENERATE(0, 1, 2);
  o.order = mode == 1 ? gravifix::SimplifyOrder::greedy : gravifix::SimplifyOrder::passes;
  if (mode == 2) o.parallel_from_vertices = 0;
  INFO("mode " << mode);
  SECTION("scan sample") {
    o.targets = {4000, 1000, 300};
    check_same_levels(small_sample(20000), o);
  }
  SECTION("noisy refinement of a coarse sample") {
    const IndexedMesh r = gravifix::noisy_refinement(small_sample(2000), 2, 0.05, 11);
    o.targets = {r.vertex_count() / 4, r.vertex_count() / 20};
    check_same_levels(r, o);
  }
}

TEST_CASE("simplify: the shuffled Stanford bunny and its noisy refinement give the same levels", "[simplify][order][real]") {
  const std::string path = gftest::shared_file("stanford_bunny/reconstruction/bun_zipper.ply");
  if (!std::filesystem::exists(path)) FAIL("shared data not present: " << path);
  IndexedMesh m = gravifix::read_ply(path).mesh;
  m.quality.clear();
  gravifix::SimplifyOptions o;
  SECTION("as scanned") {
    o.targets = {10000, 2000};
    check_same_levels(m, o);
  }
  SECTION("refined with noise, on all cores") {
    const IndexedMesh r = gravifix::noisy_refinement(m, 1, 0.05, 5);
    o.targets = {50000, 10000};
    o.parallel_from_vertices = 0;
    check_same_levels(r, o);
  }
}

TEST_CASE("clean: a shuffled copy of a defective scan cleans to the same mesh up to the renumbering", "[clean][order]") {
  gravifix::ScanSampleOptions so = gravifix::scan_sample_options_for_faces(40000);
  so.defects = true;
  const IndexedMesh m = gravifix::make_scan_sample(so);
  const IndexedMesh s = gravifix::shuffled_copy(m, 19);
  const gravifix::CleanResult a = gravifix::clean_mesh(m);
  const gravifix::CleanResult b = gravifix::clean_mesh(s);
  INFO("filled " << a.log.filled_faces << " / " << b.log.filled_faces);
  REQUIRE(a.log.success);
  CHECK(b.log.success);
  CHECK(a.log.input_intersecting_pairs > 0);
  CHECK(a.log.filled_faces > 0);
  CHECK(a.log.filled_faces == b.log.filled_faces);
  CHECK(a.log.iterations.size() == b.log.iterations.size());
  CHECK(shape_of(a.mesh) == shape_of(b.mesh));
  // Kept vertices come in the input's order, new ones after them.
  for (const auto* r : {&a, &b}) {
    const auto& ov = r->original_vertex;
    const auto first_new = std::find(ov.begin(), ov.end(), gravifix::kNoVertex);
    CHECK(std::is_sorted(ov.begin(), first_new));
    CHECK(std::all_of(first_new, ov.end(), [](uint32_t v) { return v == gravifix::kNoVertex; }));
  }
}

TEST_CASE("spatial order: coordinates spanning the whole double range still give a total order", "[simplify][order]") {
  // (1e308 - (-1e308)) overflows to infinity: no curve, the exact coordinates decide.
  const std::vector<double> P = {1e308, 0, 0, -1e308, 0, 0, 0, 1, 0, 0, -1, 0, 1e308, 0, 0};
  const auto order = gravifix::spatial_vertex_order(P.data(), 5, nullptr);
  CHECK(order == std::vector<uint32_t>{1, 3, 2, 0, 4});
}
