// `gravifix simplify` and `gravifix compare` as processes: level files, names, the orig_index
// property, nesting by position, and compare's figures.
#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include <unistd.h>

#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "gravifix_process.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;

namespace {

// `gravifix ARGS`; its stdout, then its stderr, into `out`.
int run(const std::string& args, std::string* out = nullptr) {
  const gftest::GravifixRun r = gftest::run_gravifix_line(args);
  if (out) *out = r.out + r.err;
  return r.exit_code;
}

std::set<std::array<double, 3>> positions(const gravifix::IndexedMesh& m) {
  std::set<std::array<double, 3>> s;
  for (std::size_t v = 0; v < m.vertex_count(); ++v)
    s.insert({m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]});
  return s;
}

}  // namespace

TEST_CASE("simplify CLI: nested levels named by target, with orig_index, colour and exact positions", "[cli]") {
  gftest::TempDir dir;
  gravifix::ScanSampleOptions o;
  o.rows = 60, o.cols = 120, o.defects = false, o.holes = 2;
  const std::string in = dir.file("frag_clean.ply");
  gravifix::write_ply(in, gravifix::make_scan_sample(o));
  const auto clean = gravifix::read_ply(in).mesh;

  std::string log;
  REQUIRE(run("simplify " + in + " --targets 4000,2000 --min-vertices 0", &log) == 0);
  CHECK_THAT(log, Contains("level 4K") && Contains("level 2K"));
  // The measure's time apart: the input's index once, each level's parts, the whole process.
  CHECK_THAT(log, Contains("error measure: the input's distance index and") &&
                      Contains("vertices and face centroids") && Contains("input samples to level") &&
                      Contains("whole process (read, check, simplify"));
  const auto l4 = gravifix::read_ply(dir.file("frag_4K.ply"));
  const auto l2 = gravifix::read_ply(dir.file("frag_2K.ply"));
  CHECK(std::filesystem::exists(dir.file("frag_simplify.log")));
  CHECK(l4.header.element("vertex")->find("orig_index") >= 0);
  CHECK(l4.mesh.has_colors());
  CHECK(std::abs(double(l4.mesh.vertex_count()) - 4000) <= 20);
  CHECK(std::abs(double(l2.mesh.vertex_count()) - 2000) <= 10);
  const auto all = positions(clean), p4 = positions(l4.mesh), p2 = positions(l2.mesh);
  for (const auto& p : p4) CHECK(all.count(p) == 1);
  for (const auto& p : p2) CHECK(p4.count(p) == 1);

  // Targets at or above the input size are skipped; a small input is left alone by default.
  REQUIRE(run("simplify " + in + " --targets 100000", &log) == 0);
  CHECK_THAT(log, Contains("not simplified"));
  CHECK(run("simplify " + in + " --targets 12,x") == 1);

  REQUIRE(run("compare " + in + " " + in, &log) == 0);
  CHECK_THAT(log, Contains("hausdorff"));
  REQUIRE(run("compare " + in + " " + dir.file("frag_2K.ply") + " --heatmap " + dir.file("heat.ply"), &log) == 0);
  const auto heat = gravifix::read_ply(dir.file("heat.ply"));
  CHECK(heat.mesh.quality.size() == heat.mesh.vertex_count());
  CHECK(heat.mesh.has_colors());
}

TEST_CASE("simplify CLI: an input that is not a clean manifold gets a warning, and repaired levels", "[cli]") {
  gftest::TempDir dir;
  gravifix::ScanSampleOptions o;
  o.rows = 60, o.cols = 120;  // with its defects (non-manifold edges, spikes, ...)
  const gravifix::IndexedMesh m = gravifix::make_scan_sample(o);
  gravifix::write_ply(dir.file("raw.ply"), m);
  std::string out;
  const int rc = run("simplify " + dir.file("raw.ply") + " --targets 3000 --min-vertices 100", &out);
  INFO(out);
  CHECK(rc == 0);
  CHECK_THAT(out, Contains("is not a clean manifold"));
  CHECK(std::filesystem::exists(dir.file("raw_3K.ply")));
  // A clean input gets no warning.
  o.defects = false;
  gravifix::write_ply(dir.file("ok.ply"), gravifix::make_scan_sample(o));
  CHECK(run("simplify " + dir.file("ok.ply") + " --targets 3000 --min-vertices 100", &out) == 0);
  CHECK_THAT(out, !Contains("warning"));
}

namespace {

// A closed plate: two bumpy n x n grids `thickness` apart, joined along the rim.
gravifix::IndexedMesh thin_plate(uint32_t n, double thickness) {
  gravifix::IndexedMesh m;
  for (int side = 0; side < 2; ++side)
    for (uint32_t i = 0; i < n; ++i)
      for (uint32_t j = 0; j < n; ++j) {
        const double x = double(i) / (n - 1), y = double(j) / (n - 1);
        const double z = 0.05 * std::sin(7 * x) * std::cos(5 * y) + 0.02 * std::sin(23 * x + 3 * y);
        m.positions.insert(m.positions.end(), {x, y, z - side * thickness});
      }
  const uint32_t bottom = n * n;
  auto id = [n](uint32_t i, uint32_t j) { return i * n + j; };
  for (uint32_t i = 0; i + 1 < n; ++i)
    for (uint32_t j = 0; j + 1 < n; ++j) {
      const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      m.triangles.insert(m.triangles.end(), {a, b, c, a, c, d});
      m.triangles.insert(m.triangles.end(), {bottom + a, bottom + c, bottom + b, bottom + a, bottom + d, bottom + c});
    }
  std::vector<uint32_t> rim;  // counter-clockwise seen from the top
  for (uint32_t i = 0; i + 1 < n; ++i) rim.push_back(id(i, 0));
  for (uint32_t j = 0; j + 1 < n; ++j) rim.push_back(id(n - 1, j));
  for (uint32_t i = n - 1; i > 0; --i) rim.push_back(id(i, n - 1));
  for (uint32_t j = n - 1; j > 0; --j) rim.push_back(id(0, j));
  for (std::size_t k = 0; k < rim.size(); ++k) {
    const uint32_t a = rim[k], b = rim[(k + 1) % rim.size()];
    m.triangles.insert(m.triangles.end(), {b, a, a + bottom, b, a + bottom, b + bottom});
  }
  return m;
}

}  // namespace

TEST_CASE("simplify CLI: levels below a repaired level are made from it and stay nested", "[cli]") {
  // The level check repairs a level by removing faces and vertices, and the coarser levels of the
  // same collapse sequence may still hold some of the removed vertices (found on a probe's thin
  // plate: a 20-vertex level with 3 vertices that the 22-vertex level did not have; and on the
  // real gargo scan through `run`). Collapses no longer cross a thin plate's sides (the guard,
  // next test), so the repair is made to happen with an input that is not clean: the scan
  // sample with its defects, whose crossings the levels inherit.
  gftest::TempDir dir;
  const std::string in = dir.file("raw.ply");
  gravifix::ScanSampleOptions o;
  o.rows = 60, o.cols = 120;
  gravifix::write_ply(in, gravifix::make_scan_sample(o));
  std::string log;
  const int rc = run("simplify " + in + " --targets 3000,1500,1000,700 --min-vertices 100 --out " + dir.file("L"), &log);
  INFO(log);
  CHECK(rc == 0);
  std::size_t repaired = 0;
  for (std::size_t pos = 0; (pos = log.find("repaired by the clean loop", pos)) != std::string::npos; ++pos) ++repaired;
  CHECK(repaired > 0);  // the case this is about happened
  auto finer = positions(gravifix::read_ply(in).mesh);
  for (const char* name : {"raw_3K.ply", "raw_1500.ply", "raw_1K.ply", "raw_700.ply"}) {
    INFO(name);
    const std::string path = dir.file("L") + "/" + name;
    REQUIRE(std::filesystem::exists(path));
    const auto level = positions(gravifix::read_ply(path).mesh);
    std::size_t outside = 0;
    for (const auto& p : level) outside += finer.count(p) == 0;
    CHECK(outside == 0);
    finer = level;
  }
}

TEST_CASE("simplify CLI: a thin plate's levels are made without crossings, so none needs a repair", "[cli]") {
  // Before the intersection guard, collapses pushed these plates' sides through each other and the
  // clean loop repaired the levels (removing faces and vertices, raising the error).
  std::size_t guarded = 0;
  for (double thickness : {0.002, 0.005, 0.01}) {
    INFO("thickness " << thickness);
    gftest::TempDir dir;
    const std::string in = dir.file("plate.ply");
    gravifix::write_ply(in, thin_plate(20, thickness));
    std::string log;
    const int rc = run("simplify " + in + " --targets 60,25,22,20 --min-vertices 5 --out " + dir.file("L"), &log);
    INFO(log);
    CHECK(rc == 0);
    CHECK_THAT(log, !Contains("repaired by the clean loop"));
    guarded += log.find("intersection guard, run 2") != std::string::npos;
    for (const char* name : {"plate_60.ply", "plate_25.ply", "plate_22.ply", "plate_20.ply"}) {
      INFO(name);
      const gravifix::IndexedMesh level = gravifix::read_ply(dir.file("L") + "/" + name).mesh;
      CHECK(gravifix::find_self_intersections(level).pairs.empty());
    }
  }
  CHECK(guarded > 0);  // a first, unguarded run did cross the sides
}
