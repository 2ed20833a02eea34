// Same input and options give the same output, whatever the number of threads: clean and
// simplify results are compared array by array with 1 and 2 worker threads.
#include <catch2/catch.hpp>
#include <tbb/global_control.h>

#include <cstring>

#include "sample/defect_injector.hpp"
#include "mesh/clean.hpp"
#include "sample/scan_sample.hpp"
#include "simplify/guarded_simplify.hpp"
#include "simplify/qem_simplify.hpp"

namespace {

gravifix::IndexedMesh defective_sample() {
  gravifix::ScanSampleOptions o;
  o.rows = 60, o.cols = 120, o.holes = 2, o.defects = true;
  auto m = gravifix::make_scan_sample(o);
  gravifix::inject::inject_defects(m, gravifix::inject::InjectionOptions::all(1, 5));
  gravifix::inject::drop_out_of_range_faces(m);
  return m;
}

struct Outputs {
  gravifix::IndexedMesh clean;
  std::vector<gravifix::IndexedMesh> levels;
  std::vector<gravifix::IndexedMesh> parallel_levels;  // every pass parallel
};

Outputs run_with_threads(int threads, const gravifix::IndexedMesh& in) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  Outputs o;
  o.clean = gravifix::clean_mesh(in).mesh;
  gravifix::SimplifyOptions so;
  so.targets = {3000, 1500};
  for (auto& l : gravifix::simplify_mesh(o.clean, so).levels) o.levels.push_back(std::move(l.mesh));
  so.parallel_from_vertices = 0;
  for (auto& l : gravifix::simplify_mesh(o.clean, so).levels) o.parallel_levels.push_back(std::move(l.mesh));
  return o;
}

void require_same(const gravifix::IndexedMesh& a, const gravifix::IndexedMesh& b) {
  REQUIRE(a.positions.size() == b.positions.size());
  CHECK(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(double)) == 0);
  CHECK(a.triangles == b.triangles);
  CHECK(a.colors == b.colors);
  CHECK(a.face_flags == b.face_flags);
}

}  // namespace

TEST_CASE("clean and simplify give identical arrays with 1 and 2 threads", "[determinism]") {
  const auto in = defective_sample();
  const Outputs one = run_with_threads(1, in);
  const Outputs two = run_with_threads(2, in);
  const Outputs again = run_with_threads(2, in);
  require_same(one.clean, two.clean);
  require_same(two.clean, again.clean);
  REQUIRE(one.levels.size() == 2);
  REQUIRE(two.levels.size() == 2);
  for (std::size_t k = 0; k < one.levels.size(); ++k) require_same(one.levels[k], two.levels[k]);
  REQUIRE(one.parallel_levels.size() == 2);
  REQUIRE(two.parallel_levels.size() == 2);
  REQUIRE(again.parallel_levels.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    require_same(one.parallel_levels[k], two.parallel_levels[k]);
    require_same(two.parallel_levels[k], again.parallel_levels[k]);
  }
}

TEST_CASE("parallel simplify of a 150K-vertex sample gives identical levels with 1, 2 and 3 threads", "[determinism]") {
  gravifix::ScanSampleOptions so = gravifix::scan_sample_options_for_faces(300000);
  so.defects = false;
  const auto m = gravifix::make_scan_sample(so);
  REQUIRE(m.vertex_count() >= 65536);  // the default parallel_from_vertices
  auto levels = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    gravifix::SimplifyOptions o;
    o.targets = {40000, 8000};
    return gravifix::simplify_mesh(m, o);
  };
  const auto one = levels(1), two = levels(2), three = levels(3);
  REQUIRE(one.levels.size() == 2);
  REQUIRE(two.levels.size() == 2);
  REQUIRE(three.levels.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    require_same(one.levels[k].mesh, two.levels[k].mesh);
    require_same(one.levels[k].mesh, three.levels[k].mesh);
    CHECK(one.levels[k].original_index == two.levels[k].original_index);
  }
  CHECK(one.collapses == two.collapses);
  CHECK(one.evaluations == two.evaluations);
}

TEST_CASE("guarded simplify of a thin plate gives identical levels with 1 and 2 threads", "[determinism][guard]") {
  // Every pass parallel: the workers leave collapses that move a watched face to the serial part.
  const auto m = gravifix::make_thin_plate(100, 0.004, 8);
  auto levels = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    gravifix::SimplifyOptions o;
    o.targets = {2500, 1000, 333, 100};
    o.parallel_from_vertices = 0;
    return gravifix::simplify_guarded(m, o);
  };
  const auto one = levels(1), two = levels(2);
  CHECK(one.guarded_faces > 0);  // the guard ran
  REQUIRE(one.levels.size() == 4);
  REQUIRE(two.levels.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) {
    require_same(one.levels[k].mesh, two.levels[k].mesh);
    CHECK(one.levels[k].original_index == two.levels[k].original_index);
    CHECK(one.levels[k].intersecting_pairs == 0);
  }
  CHECK(one.rejections.intersection == two.rejections.intersection);
}
