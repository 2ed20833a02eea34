// `run`, the out-of-core pipeline, through its library entry point: tiny clusters force cell
// walls through every part of a scan (and through defects), and the result must meet every clean
// guarantee, keep the native boundary of the single-cluster run, give levels of about the same
// error, and be byte-identical for 1 and 2 threads.
#include <catch2/catch.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include "clean_checks.hpp"
#include "sample/defect_injector.hpp"
#include "test_meshes.hpp"
#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/status_string.hpp"
#include "pipeline/run_pipeline.hpp"
#include "report/run_log.hpp"
#include "pipeline/locked_fans.hpp"
#include "pipeline/run_plan.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "shared_data.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

struct Outcome {
  gravifix::RunResult result;
  gravifix::StatusString status;
  gravifix::PlyData clean;
  std::string dir;
};

Outcome run_in(const gftest::TempDir& tmp, const std::string& sub, const std::string& input, uint64_t cluster_faces,
               std::vector<uint64_t> targets = {}, uint64_t min_vertices = 1000) {
  const std::string dir = tmp.file(sub);
  fs::create_directories(dir);
  gravifix::RunOptions o;
  o.out_dir = dir;
  o.cluster_faces = cluster_faces;
  o.targets = std::move(targets);
  o.min_vertices = min_vertices;
  Outcome out;
  out.result = gravifix::run_pipeline(input, o);
  out.status = gravifix::parse_status_string(out.result.status);
  out.clean = gravifix::read_ply(out.result.clean_path);
  out.dir = dir;
  return out;
}

void require_clean(const gravifix::IndexedMesh& m) { gftest::check_independently_clean(m); }

uint64_t loops_out(const Outcome& o) { return o.status.before_after("loops").second; }

double level_error(const Outcome& o, const std::string& key) {
  const std::string v = o.status.get(key);  // V/F/MAXERR[/r]
  const auto a = v.find('/'), b = v.find('/', a + 1);
  return std::stod(v.substr(b + 1));
}

gravifix::IndexedMesh sample_with_defects(uint64_t faces, uint64_t seed) {
  gravifix::IndexedMesh m = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(faces));
  auto opt = gravifix::inject::InjectionOptions::all(2, seed);
  opt.count(gravifix::inject::DefectKind::out_of_range_index) = 0;  // not writable as a valid PLY
  gravifix::inject::inject_defects(m, opt);
  return m;
}

// A level is clean, and each of its vertices is the clean-mesh vertex its orig_index names: same
// position and colour, bit for bit.
void check_level_vertices(const std::string& path, const gravifix::IndexedMesh& clean) {
  INFO(path);
  // orig_index is read back from the file by a small parser of the header we wrote.
  const gravifix::PlyData lv = gravifix::read_ply(path);
  require_clean(lv.mesh);
  const std::string text = gftest::read_bytes(path);
  const std::size_t body = text.find("end_header\n") + 11;
  REQUIRE(text.find("property int orig_index") != std::string::npos);
  const std::size_t stride = 3 * 4 + (clean.has_colors() ? 4 : 0) + 4;
  for (std::size_t v = 0; v < lv.mesh.vertex_count(); ++v) {
    int32_t oi;
    std::memcpy(&oi, text.data() + body + v * stride + stride - 4, 4);
    REQUIRE(oi >= 0);
    REQUIRE(std::size_t(oi) < clean.vertex_count());
    for (int c = 0; c < 3; ++c) REQUIRE(lv.mesh.positions[3 * v + c] == clean.positions[3 * std::size_t(oi) + c]);
    if (clean.has_colors())
      for (int c = 0; c < 4; ++c) REQUIRE(lv.mesh.colors[4 * v + c] == clean.colors[4 * std::size_t(oi) + c]);
  }
}

}  // namespace

TEST_CASE("run: tiny clusters on an injected-defect sample meet every guarantee of the single-cluster run", "[run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("sherd.ply");
  gravifix::write_ply(in, sample_with_defects(120000, 7));
  const Outcome one = run_in(tmp, "one", in, 0, {15000});
  const Outcome many = run_in(tmp, "many", in, 2000, {15000});
  REQUIRE(many.result.clusters >= 32);
  // The verification took the clusters' proof for most faces (and still found the file clean,
  // which require_clean confirms with every pair searched).
  const std::string log = gftest::read_bytes(many.dir + "/sherd.log.jsonl");
  const std::size_t verify = log.find("{\"routine\": \"verify\"");
  REQUIRE(verify != std::string::npos);
  const std::string line = log.substr(verify, log.find('\n', verify) - verify);
  CHECK(line.find("\"proof_matched\": true") != std::string::npos);
  const std::size_t at = line.find("\"proven_faces\": ");
  REQUIRE(at != std::string::npos);
  CHECK(std::stoull(line.substr(at + 16)) > many.clean.mesh.face_count() / 2);
  CHECK(one.result.clusters == 1);
  CHECK(one.result.clean_ok);
  CHECK(many.result.clean_ok);
  require_clean(many.clean.mesh);
  CHECK(loops_out(many) == loops_out(one));
  CHECK(many.status.get("native") == one.status.get("native"));
  CHECK(many.status.get("result") == "clean");
  // Same accuracy as in core: the level's max error within 5 % (the error is an absolute figure
  // in % of the diagonal, so compare with a floor for tiny values).
  const double e1 = level_error(one, "l15k"), em = level_error(many, "l15k");
  CHECK(em <= e1 * 1.05 + 1e-4);
}

TEST_CASE("run: a stitched mesh larger than the plan is reduced piece by piece at nearly the same accuracy", "[run]") {
  // Tiny clusters leave most of the mesh in the full-resolution band; targets well under it make
  // the stitched mesh far larger than the global pass's plan (2.5x the largest target).
  gftest::TempDir tmp;
  const std::string in = tmp.file("sherd.ply");
  gravifix::write_ply(in, sample_with_defects(120000, 11));
  const Outcome one = run_in(tmp, "one", in, 0, {8000, 4000});
  const Outcome many = run_in(tmp, "many", in, 2000, {8000, 4000});
  REQUIRE(many.result.clusters >= 32);
  CHECK(many.result.log_text.find("simplify in pieces") != std::string::npos);
  CHECK(one.result.log_text.find("simplify in pieces") == std::string::npos);
  CHECK(many.result.clean_ok);
  CHECK(many.result.levels_ok);
  CHECK(many.status.get("native") == one.status.get("native"));
  // The level errors are single worst points, which move with the collapse order: with the cost
  // normalised by area (the bunny's 10K max 0.1232 -> 0.0817 %) the single-cluster 4K level went
  // 0.1677 -> 0.1247 % and the piecewise one 0.1699 -> 0.1453 %, better than either was, but 17 %
  // above the single-cluster run. The bound is what the piecewise pass may cost, not a claim
  // that it costs nothing (docs/run.md, stage 8).
  for (const std::string key : {"l8k", "l4k"}) {
    const double e1 = level_error(one, key), em = level_error(many, key);
    INFO(key << ": one cluster " << e1 << " %, many " << em << " %");
    CHECK(em <= e1 * 1.25 + 1e-4);
  }
  // Every level vertex is a clean-mesh vertex, bit for bit, through the piecewise pass too.
  for (const std::string& path : many.result.level_paths) check_level_vertices(path, many.clean.mesh);
}

// Calls body(path, stem) for each of the real scans in ../shared/data that is there.
template <class Body>
void for_each_shared_scan(std::initializer_list<const char*> rels, Body&& body) {
  for (const char* rel : rels) {
    const std::string in = gftest::shared_file(rel);
    if (!gftest::shared_present(in)) continue;
    INFO(rel);
    body(in, fs::path(rel).stem().string());
  }
}

TEST_CASE("run: the zipper bunnies (flaps, faces stored twice, folds) come out clean through clusters as in core", "[run]") {
  gftest::TempDir tmp;
  for_each_shared_scan({"stanford_bunny/reconstruction/bun_zipper_res2.ply", "stanford_bunny/reconstruction/bun_zipper_res3.ply",
                        "stanford_bunny/reconstruction/bun_zipper_res4.ply"}, [&](const std::string& in, const std::string& name) {
    const Outcome one = run_in(tmp, name + "_one", in, 0, {500});
    REQUIRE(one.result.clean_ok);
    require_clean(one.clean.mesh);
    for (uint64_t cluster_faces : {150u, 300u}) {  // res4 has 948 faces
      INFO("clusters of " << cluster_faces << " faces");
      const Outcome many = run_in(tmp, name + "_" + std::to_string(cluster_faces), in, cluster_faces, {500});
      CHECK(many.result.clusters > 1);
      CHECK(many.result.clean_ok);
      require_clean(many.clean.mesh);
      CHECK(loops_out(many) == loops_out(one));
      CHECK(many.status.get("native") == one.status.get("native"));
    }
  });
}

TEST_CASE("run: real scans through tiny clusters keep their native boundary and stay clean", "[run]") {
  gftest::TempDir tmp;
  for_each_shared_scan({"stanford_bunny/reconstruction/bun_zipper.ply", "meshlab_sample/Laurana50k.ply", "3dhop/mesh_vc.ply"},
                       [&](const std::string& in, const std::string& name) {
    const Outcome one = run_in(tmp, name + "_one", in, 0, {10000});
    const Outcome many = run_in(tmp, name + "_many", in, 2000, {10000});
    CHECK(many.result.clusters > 8);
    // Each of these comes out clean in core and through clusters (README), and has a 10K level
    // (over 25K vertices each).
    CHECK(one.result.clean_ok);
    CHECK(many.result.clean_ok);
    require_clean(many.clean.mesh);
    CHECK(loops_out(many) == loops_out(one));
    CHECK(many.status.get("native") == one.status.get("native"));
    CHECK(many.clean.mesh.has_colors() == one.clean.mesh.has_colors());
    REQUIRE_NOTHROW(one.status.get("l10k"));
    REQUIRE_NOTHROW(many.status.get("l10k"));
    const double e1 = level_error(one, "l10k"), em = level_error(many, "l10k");
    INFO("l10k: one cluster " << e1 << " %, many " << em << " %");
    // Frozen cluster borders make the pre-simplification take other collapses: over cluster
    // sizes of 1000-5000 faces the bunny's 10K level measured 0.99-1.16x the one-cluster error.
    CHECK(em <= e1 * 1.10 + 1e-4);
  });
}

namespace {

// A flat grid [0,1]x[0,1] of n x n quads, two triangles each, z = 0.
gravifix::IndexedMesh grid(uint32_t n) {
  gravifix::IndexedMesh m;
  for (uint32_t j = 0; j <= n; ++j)
    for (uint32_t i = 0; i <= n; ++i) {
      m.positions.push_back(double(i) / n);
      m.positions.push_back(double(j) / n);
      m.positions.push_back(0.01 * std::sin(7.0 * i / n) * std::cos(5.0 * j / n));
    }
  auto id = [n](uint32_t i, uint32_t j) { return j * (n + 1) + i; };
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.insert(m.triangles.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// grid(n) without the quads (i, j) where hole(i, j).
template <class Hole>
gravifix::IndexedMesh grid_without(uint32_t n, Hole hole) {
  gravifix::IndexedMesh m = grid(n);
  std::vector<uint32_t> kept;
  for (std::size_t f = 0; f < m.face_count(); ++f)
    if (!hole(uint32_t(f / 2 % n), uint32_t(f / 2 / n)))
      kept.insert(kept.end(), &m.triangles[3 * f], &m.triangles[3 * f] + 3);
  m.triangles = kept;
  return m;
}

// Checks a run of `m` in two clusters (the kd split of a square grid is at x = 0.5) against one.
void check_across_wall(const gravifix::IndexedMesh& m, const char* what) {
  INFO(what);
  gftest::TempDir tmp;
  const std::string in = tmp.file("wall.ply");
  gravifix::write_ply(in, m);
  const uint64_t half = m.face_count() / 2 + 1;
  const Outcome one = run_in(tmp, "one", in, 0, {}, 1u << 30);
  const Outcome two = run_in(tmp, "two", in, half, {}, 1u << 30);
  CHECK(two.result.clusters == 2);
  CHECK(one.result.clean_ok);
  CHECK(two.result.clean_ok);
  require_clean(two.clean.mesh);
  CHECK(loops_out(two) == loops_out(one));
  CHECK(two.status.get("native") == one.status.get("native"));
}

}  // namespace

TEST_CASE("run: defects straddling a cell wall", "[run]") {
  const uint32_t n = 60;  // the wall is the column of vertices at x = 0.5 (i = 30)
  SECTION("an intersecting pair with one face on each side") {
    gravifix::IndexedMesh m = grid(n);
    // A tall thin triangle standing on the left of the wall, leaning over it and piercing down
    // through a face right of the wall.
    const uint32_t a = static_cast<uint32_t>(m.vertex_count());
    m.positions.insert(m.positions.end(), {0.47, 0.50, 0.02, 0.47, 0.52, 0.02, 0.545, 0.51, -0.05});
    m.triangles.insert(m.triangles.end(), {a, a + 1, a + 2});
    check_across_wall(m, "intersecting pair");
  }
  SECTION("a created hole across the wall (degenerate faces on both sides)") {
    gravifix::IndexedMesh m = grid(n);
    // Move the vertex at the wall onto the segment between its left and right neighbours: the
    // faces around it that span that segment become exactly degenerate, on both sides.
    const uint32_t v = 30 * (n + 1) + 30, l = v - 1, r = v + 1;
    for (int c = 0; c < 3; ++c) m.positions[3 * v + c] = 0.5 * (m.positions[3 * l + c] + m.positions[3 * r + c]);
    check_across_wall(m, "created hole");
  }
  SECTION("a duplicate vertex pair across the wall") {
    gravifix::IndexedMesh m = grid(n);
    // Faces right of the wall use a copy of each wall vertex in rows 20..40 (a crack on the wall).
    for (uint32_t j = 20; j <= 40; ++j) {
      const uint32_t v = j * (n + 1) + 30, copy = static_cast<uint32_t>(m.vertex_count());
      m.positions.insert(m.positions.end(), {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]});
      for (std::size_t f = 0; f < m.face_count(); ++f) {
        uint32_t* t = &m.triangles[3 * f];
        const double cx = (m.positions[3 * t[0]] + m.positions[3 * t[1]] + m.positions[3 * t[2]]) / 3;
        if (cx > 0.5)
          for (int k = 0; k < 3; ++k)
            if (t[k] == v) t[k] = copy;
      }
    }
    check_across_wall(m, "duplicate vertices");
  }
}

TEST_CASE("run: a double-sided sheet (every face twice, both windings) keeps its rim native through clusters", "[run]") {
  // Its input has no boundary edge at all (each edge has a face of each winding); the rim becomes
  // the boundary once the duplicates go, and is native as in core.
  gravifix::IndexedMesh m = grid(20);
  const std::size_t nf = m.face_count();
  for (std::size_t f = 0; f < nf; ++f)
    m.triangles.insert(m.triangles.end(), {m.triangles[3 * f], m.triangles[3 * f + 2], m.triangles[3 * f + 1]});
  gftest::TempDir tmp;
  const std::string in = tmp.file("two_sided.ply");
  gravifix::write_ply(in, m);
  const Outcome one = run_in(tmp, "one", in, 0, {}, 1u << 30);
  REQUIRE(one.result.clean_ok);
  CHECK(one.status.get("native") == "80/80");
  for (uint64_t cluster_faces : {300u, 1000u}) {
    INFO("clusters of " << cluster_faces << " faces");
    const Outcome many = run_in(tmp, "c" + std::to_string(cluster_faces), in, cluster_faces, {}, 1u << 30);
    CHECK(many.result.clusters > 1);
    CHECK(many.result.clean_ok);
    CHECK(many.status.get("native") == one.status.get("native"));
  }
}

TEST_CASE("run: flaps stored twice on a rim, wound against it, stay native through clusters", "[run]") {
  // A triangle on each edge of the grid's bottom border, outside it, stored twice with both
  // windings, the first copy wound like the border face (against it). Once the copy goes the
  // flap extends the surface, its two free edges are native, and it is flipped to agree with the
  // border. A cluster tags those edges in the winding the flap has there; when the flap reaches
  // the band, the band flips it, so the natives were compared as half-edges against the other
  // direction: "missing" and "open" at once (native=.../..., result=partial, through 300- and
  // 1000-face clusters of a fuzzed bunny). They are compared as edges now.
  const uint32_t n = 20;
  gravifix::IndexedMesh m = grid(n);
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t a = i, b = i + 1, x = static_cast<uint32_t>(m.vertex_count());
    m.positions.insert(m.positions.end(), {(i + 0.5) / n, -0.4 / n, 0.0});
    m.triangles.insert(m.triangles.end(), {a, b, x, x, b, a});
  }
  gftest::TempDir tmp;
  const std::string in = tmp.file("flaps.ply");
  gravifix::write_ply(in, m);
  const Outcome one = run_in(tmp, "one", in, 0, {}, 1u << 30);
  REQUIRE(one.result.clean_ok);
  CHECK(one.status.get("native") == "100/100");  // the border with each bottom edge a flap's two
  for (uint64_t cluster_faces : {60u, 150u, 300u}) {
    INFO("clusters of " << cluster_faces << " faces");
    const Outcome many = run_in(tmp, "c" + std::to_string(cluster_faces), in, cluster_faces, {}, 1u << 30);
    CHECK(many.result.clusters > 1);
    CHECK(many.result.clean_ok);
    CHECK(many.status.get("native") == one.status.get("native"));
    CHECK(many.status.get("flip") == one.status.get("flip"));
  }
}

TEST_CASE("run: a native hole that touches itself at a vertex, through clusters of every size", "[run]") {
  // Two quads removed corner to corner: one hole whose outline passes its shared corner twice (a
  // pinch). The clean widens it there by a face. Where that corner sits on a cell wall the band
  // widens it, after the clusters reported their native edges: the band now takes the removed
  // faces' edges out of the native list and adds the exposed ones (this reported native=86/88,
  // result=partial).
  const gravifix::IndexedMesh m = grid_without(20, [](uint32_t i, uint32_t j) { return (i == 9 && j == 9) || (i == 10 && j == 10); });
  gftest::TempDir tmp;
  const std::string in = tmp.file("fig8.ply");
  gravifix::write_ply(in, m);
  const Outcome one = run_in(tmp, "one", in, 0, {}, 1u << 30);
  REQUIRE(one.result.clean_ok);
  REQUIRE(one.result.clusters == 1);
  for (uint64_t cluster_faces : {60u, 150u, 300u, 500u}) {
    INFO("clusters of " << cluster_faces << " faces");
    const Outcome many = run_in(tmp, "c" + std::to_string(cluster_faces), in, cluster_faces, {}, 1u << 30);
    CHECK(many.result.clusters > 1);
    CHECK(many.result.clean_ok);
    CHECK(many.status.get("native") == one.status.get("native"));
    if (many.result.clean_ok) require_clean(many.clean.mesh);
  }
}

TEST_CASE("run: split scans join close components as in core", "[run]") {
  // clean's case (test_clean.cpp): two grids 0.1 apart, 0.25 median edges being the tolerance.
  // With the same spacing the facing boundary edges pair up and the pieces become one; with the
  // right one twice as fine only every other vertex has a partner: not joined, the larger kept.
  // Split scans used to keep the largest piece only.
  gftest::TempDir tmp;
  for (const bool matching : {true, false}) {
    INFO((matching ? "matching spacing" : "spacing 1 against 0.5"));
    gravifix::IndexedMesh m;
    gftest::append_flat_grid(m, 0.0, 1.0, 10, 20);
    if (matching) gftest::append_flat_grid(m, 10.1, 1.0, 10, 20);
    else gftest::append_flat_grid(m, 10.1, 0.498, 20, 40);  // area 199.2 against 200
    const std::string name = matching ? "join" : "apart";
    const std::string in = tmp.file(name + ".ply");
    gravifix::write_ply(in, m);
    const Outcome one = run_in(tmp, name + "_one", in, 0, {}, 1u << 30);
    REQUIRE(one.result.clusters == 1);
    REQUIRE(one.result.clean_ok);
    CHECK(one.status.get("dropped") == (matching ? "0" : "1"));
    for (uint64_t cluster_faces : {60u, 150u, 400u}) {
      INFO("clusters of " << cluster_faces << " faces");
      const Outcome many = run_in(tmp, name + "_c" + std::to_string(cluster_faces), in, cluster_faces, {}, 1u << 30);
      CHECK(many.result.clusters > 1);
      CHECK(many.result.clean_ok);
      // (Not `loops`: a split scan counts the input's loops on the surface the partition kept,
      // after joining and dropping: 1 here, against 2 in core. docs/status-string.md.)
      for (const char* key : {"shells", "f", "dropped", "native"}) {
        INFO(key);
        CHECK(many.status.get(key) == one.status.get(key));
      }
      CHECK(many.clean.mesh.face_count() == (matching ? 800u : 400u));
      const bool says_joined = many.result.log_text.find(matching ? "1 joined (21 vertices snapped" : "0 joined (0 vertices snapped") != std::string::npos;
      CHECK(says_joined);
      if (many.result.clean_ok) require_clean(many.clean.mesh);
    }
  }
}

TEST_CASE("run: a real scan cracked in two is joined back through clusters", "[run]") {
  // The cleaned bunny cut at the median x: the faces right of it get their own copies of the
  // seam vertices, moved by up to 0.05 median edges (under the 0.25 tolerance). A split run used
  // to keep one half; it now snaps the copies back onto the originals, so the whole bunny comes
  // back, at the original positions.
  const std::string src = gftest::shared_file("stanford_bunny/reconstruction/bun_zipper.ply");
  if (!gftest::shared_present(src)) return;
  const gravifix::IndexedMesh bunny = gravifix::clean_mesh(gravifix::read_ply(src).mesh).mesh;
  const std::size_t nf = bunny.face_count();
  std::vector<double> xs;
  for (std::size_t v = 0; v < bunny.vertex_count(); ++v) xs.push_back(bunny.positions[3 * v]);
  std::nth_element(xs.begin(), xs.begin() + xs.size() / 2, xs.end());
  const double cut = xs[xs.size() / 2];
  auto right = [&](std::size_t f) {
    double x = 0;
    for (int k = 0; k < 3; ++k) x += bunny.positions[3 * std::size_t(bunny.triangles[3 * f + k])];
    return x / 3 > cut;
  };
  std::vector<uint8_t> left_uses(bunny.vertex_count(), 0);
  for (std::size_t f = 0; f < nf; ++f)
    if (!right(f))
      for (int k = 0; k < 3; ++k) left_uses[bunny.triangles[3 * f + k]] = 1;
  std::vector<double> len;
  for (std::size_t f = 0; f < nf; f += 10) {
    const double* a = &bunny.positions[3 * std::size_t(bunny.triangles[3 * f])];
    const double* b = &bunny.positions[3 * std::size_t(bunny.triangles[3 * f + 1])];
    len.push_back(std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2])));
  }
  std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
  const double shift = 0.05 * len[len.size() / 2];
  gravifix::IndexedMesh cracked = bunny;
  cracked.attributes = {};  // the copies below get no confidence or intensity
  std::vector<uint32_t> copy(bunny.vertex_count(), UINT32_MAX);
  uint32_t copies = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!right(f)) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t& v = cracked.triangles[3 * f + k];
      if (!left_uses[v]) continue;
      if (copy[v] == UINT32_MAX) {
        copy[v] = static_cast<uint32_t>(cracked.vertex_count());
        const double d = (copies++ % 2 ? 1 : -1) * shift;  // alternate sides of the seam
        cracked.positions.insert(cracked.positions.end(),
                                 {bunny.positions[3 * v] + d, bunny.positions[3 * v + 1] - d, bunny.positions[3 * v + 2] + d});
      }
      v = copy[v];
    }
  }
  REQUIRE(copies > 100);
  gftest::TempDir tmp;
  const std::string in = tmp.file("cracked.ply");
  gravifix::write_ply(in, cracked);
  const Outcome many = run_in(tmp, "many", in, 5000);
  CHECK(many.result.clusters > 8);
  CHECK(many.result.clean_ok);
  CHECK(many.status.get("dropped") == "0");
  CHECK(many.clean.mesh.face_count() == nf);
  CHECK(many.clean.mesh.vertex_count() == bunny.vertex_count());
  CHECK(many.result.log_text.find("joined (" + std::to_string(copies) + " vertices snapped") != std::string::npos);
  if (many.result.clean_ok) require_clean(many.clean.mesh);
}

TEST_CASE("run: many pinched native holes on cell walls keep their fans apart", "[run]") {
  // 49 figure-8 holes (two quads removed corner to corner, every 6 quads): with small clusters
  // many pinch corners sit on a cell wall, where one fan is an interior face of a cluster (a
  // frozen ghost in the band) and the other a band face. The band split no vertex with a frozen
  // face, then removed and refilled the same face every iteration: nmv=9, result=partial at
  // 100-face clusters. Now the fan with the frozen face keeps the vertex and the other is split
  // off and widened like in core.
  const gravifix::IndexedMesh m = grid_without(40, [](uint32_t i, uint32_t j) {
    return (i % 6 == 2 && j % 6 == 2) || (i % 6 == 3 && j % 6 == 3);
  });
  gftest::TempDir tmp;
  const std::string in = tmp.file("fig8s.ply");
  gravifix::write_ply(in, m);
  const Outcome one = run_in(tmp, "one", in, 0, {}, 1u << 30);
  REQUIRE(one.result.clean_ok);
  REQUIRE(one.status.get("loops") == "37>37");
  for (uint64_t cluster_faces : {100u, 300u}) {
    INFO("clusters of " << cluster_faces << " faces");
    const Outcome many = run_in(tmp, "c" + std::to_string(cluster_faces), in, cluster_faces, {}, 1u << 30);
    CHECK(many.result.clusters > 1);
    CHECK(many.result.clean_ok);
    CHECK(many.status.get("nmv") == "49>0");
    CHECK(many.status.get("native") == one.status.get("native"));
    if (many.result.clean_ok) require_clean(many.clean.mesh);
  }
}

TEST_CASE("run: the output is byte-identical for 1 and 2 threads", "[run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("sherd.ply");
  gravifix::write_ply(in, sample_with_defects(60000, 3));
  Outcome a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = run_in(tmp, "t1", in, 3000, {8000});
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = run_in(tmp, "t2", in, 3000, {8000});
  }
  CHECK(a.result.status == b.result.status);
  for (const char* f : {"sherd_clean.ply", "sherd_8K.ply", "sherd.status"})
    CHECK(gftest::read_bytes(a.dir + "/" + f) == gftest::read_bytes(b.dir + "/" + f));
}

TEST_CASE("run: the stage lines add up to the run's wall time", "[run]") {
  // Each stage's line, the levels' checks and writes, and what the stages leave to free between
  // them: nothing of the run is in no line (docs/run.md, stage 9).
  gftest::TempDir tmp;
  const std::string in = tmp.file("sherd.ply");
  gravifix::write_ply(in, sample_with_defects(60000, 5));
  const Outcome o = run_in(tmp, "a", in, 8000, {8000});
  const gravifix::report::RunLog log = gravifix::report::read_run_log(o.dir + "/sherd.log.jsonl");
  const std::set<std::string> stages = {"map", "partition", "clusters", "band", "stitch and write clean", "verify",
                                        "simplify in pieces", "simplify", "check and write levels", "measure error",
                                        "between stages"};
  double sum = 0;
  std::set<std::string> seen;
  for (const auto& st : log.stages)
    if (stages.count(st.routine)) sum += st.seconds, seen.insert(st.routine);
  for (const std::string& st : stages)
    if (st != "simplify in pieces") CHECK(seen.count(st) == 1);  // the pieces pass runs only for a large band
  CHECK(log.seconds > 0);
  CHECK(sum <= log.seconds);
  CHECK(sum >= 0.98 * log.seconds);
}

TEST_CASE("run: at the default plan the thread count does not change a byte", "[run][determinism]") {
  // A budget small enough that the plan cuts this sample into several clusters by itself (no
  // fixed cluster size): the cut must come from the input and the budget, not from the cores.
  gftest::TempDir tmp;
  const std::string in = tmp.file("sherd.ply");
  gravifix::write_ply(in, sample_with_defects(260000, 5));
  std::vector<std::string> bytes;
  for (unsigned threads : {1u, 2u, 3u}) {
    const std::string dir = tmp.file("t" + std::to_string(threads));
    fs::create_directories(dir);
    gravifix::RunOptions o;
    o.out_dir = dir;
    o.memory_budget = uint64_t(160) << 20;
    o.threads = threads;
    o.targets = {20000};
    o.min_vertices = 1000;
    const gravifix::RunResult r = gravifix::run_pipeline(in, o);
    INFO("threads " << threads << ": " << r.clusters << " clusters, " << r.status);
    CHECK(r.clusters > 1);
    CHECK(r.clean_ok);
    bytes.push_back(gftest::read_bytes(dir + "/sherd_clean.ply") + gftest::read_bytes(dir + "/sherd_20K.ply") +
                    gftest::read_bytes(dir + "/sherd.status"));
  }
  CHECK(bytes[0] == bytes[1]);
  CHECK(bytes[0] == bytes[2]);
}

namespace {

// A black-box tester's random defect mesh (seed 23 of its generator, ported with the draws it
// made): a bumpy 60 x 60 grid whose surface is rolled over itself in four places (each a band of
// self-intersections), three holes, six vertices pulled sideways, two spikes, a fin and two
// duplicate faces, scaled by 1e-5.
gravifix::IndexedMesh rolled_grid() {
  const int n = 60;
  const double h = 1.0 / (n - 1), pi = std::acos(-1.0);
  std::vector<double> P;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = i * h, y = j * h;
      P.insert(P.end(), {x, y, 0.05 * std::sin(7 * x) * std::cos(5 * y) + 0.02 * std::sin(23 * x + 3 * y)});
    }
  std::vector<std::array<uint32_t, 3>> F;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const uint32_t a = i * n + j, b = (i + 1) * n + j, c = (i + 1) * n + j + 1, d = i * n + j + 1;
      F.push_back({a, b, c});
      F.push_back({a, c, d});
    }
  for (auto [cx, cy, w] : {std::array<double, 3>{0.6163598483944186, 0.5848749325269385, 0.04771865345905817},
                           {0.2682248300787976, 0.5920073128007525, 0.09120742635790965},
                           {0.3210674806642438, 0.3308111822514416, 0.08299507815541497},
                           {0.4824198024015651, 0.4491331583844269, 0.06094886828305718}})
    for (std::size_t v = 0; v < P.size() / 3; ++v) {
      double* p = &P[3 * v];
      const double wgt = std::exp(-((p[0] - cx) * (p[0] - cx) + (p[1] - cy) * (p[1] - cy)) / (w * w));
      const double b = 1.67 * wgt * w / 3, ph = (p[0] - cx) / w * pi * 1.5;
      p[0] -= b * std::sin(ph);
      p[2] -= b * std::cos(ph) * wgt;
    }
  for (auto [cx, cy, r] : {std::array<double, 3>{0.1946976272005844, 0.46826631613809067, 0.038087196775980645},
                           {0.42235372730342124, 0.5282084735333574, 0.06101538152433307},
                           {0.5873266640247605, 0.6698931177220003, 0.021093041346724805}}) {
    std::vector<std::array<uint32_t, 3>> kept;
    for (const auto& t : F) {
      double c[2] = {0, 0};
      for (uint32_t v : t) c[0] += P[3 * v] / 3, c[1] += P[3 * v + 1] / 3;
      if (std::hypot(c[0] - cx, c[1] - cy) > r) kept.push_back(t);
    }
    F.swap(kept);
  }
  for (auto [v, d, ang] : {std::array<double, 3>{1095, 2.175712587759837, 5.349133344822522},
                           {2285, 2.8902526426128334, 0.08057002956820959},
                           {920, 1.6559830032288967, 3.925156061959269},
                           {2827, 2.5759530483328623, 5.321834230001853},
                           {2057, 2.342469805263293, 5.398566461677396},
                           {3171, 2.0958577245754615, 1.4662494614280979}}) {
    P[3 * std::size_t(v)] += d * h * std::cos(ang);
    P[3 * std::size_t(v) + 1] += d * h * std::sin(ang);
  }
  for (auto [v, dz, dx] : {std::array<double, 3>{2017, -0.17446936124221019, 1.9628272145775982},
                           {3253, -0.2203193937666328, -2.9974763742417867}}) {
    P[3 * std::size_t(v) + 2] += dz;
    P[3 * std::size_t(v)] += dx * h;
  }
  const auto fin = F[2369];
  const auto fv = static_cast<uint32_t>(P.size() / 3);
  P.insert(P.end(), {P[3 * fin[0]] + 2 * h, P[3 * fin[0] + 1] + 0.7 * h, P[3 * fin[0] + 2] + 0.8 * h});
  F.push_back({fin[0], fin[1], fv});
  F.push_back(F[6645]);
  F.push_back({F[6657][2], F[6657][1], F[6657][0]});
  gravifix::IndexedMesh m;
  for (double x : P) m.positions.push_back(x * 1e-5);
  for (const auto& t : F) m.triangles.insert(m.triangles.end(), t.begin(), t.end());
  return m;
}

}  // namespace

TEST_CASE("run: a created hole a cluster leaves open goes to the band (in core: clean)", "[run]") {
  // Through 300-face clusters one cluster's loop undid a fill whose patches met the surface more
  // than what they replaced, and left the hole open: interior faces, which no later pass sees.
  // The band filled the part of its outline at its rim with a patch that met itself, refilled it
  // the same way for 8 iterations, and the run ended partial (intersecting_pairs=1
  // open_created_edges=20). The cluster now hands those input faces to the band.
  gftest::TempDir tmp;
  const std::string in = tmp.file("rolled.ply");
  const gravifix::IndexedMesh m = rolled_grid();
  REQUIRE(m.face_count() == 6841);
  gravifix::write_ply(in, m);
  const gravifix::CleanResult core = gravifix::clean_mesh(gravifix::read_ply(in).mesh);
  REQUIRE(core.log.success);
  for (uint64_t cluster_faces : {300u, 1000u}) {
    INFO("clusters of " << cluster_faces << " faces");
    const Outcome o = run_in(tmp, "c" + std::to_string(cluster_faces), in, cluster_faces, {1000, 100}, 10);
    CHECK(o.result.clusters > 4);
    CHECK(o.result.clean_ok);
    CHECK(o.status.get("result") == "clean");
    if (o.result.clean_ok) require_clean(o.clean.mesh);
  }
}

namespace {

// The numbers a JSON lines log gives for `key`, in order (a flat search: the run's own fields).
std::vector<double> json_numbers(const std::string& text, const std::string& key) {
  std::vector<double> out;
  const std::string k = "\"" + key + "\": ";
  for (std::size_t at = text.find(k); at != std::string::npos; at = text.find(k, at + 1))
    out.push_back(std::strtod(text.c_str() + at + k.size(), nullptr));
  return out;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("run: a locked vertex with two fans gets a copy per extra fan", "[run][fans]") {
  // Two triangles touching at vertex 0 only (a wall vertex whose fan left the piece and came back).
  gravifix::IndexedMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0};
  m.colors = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20};
  m.triangles = {0, 1, 2, 0, 3, 4};
  REQUIRE(gravifix::diagnose_mesh(m).nonmanifold_vertices == 1);
  std::vector<uint8_t> unlocked(5, 0);
  gravifix::IndexedMesh same = m;
  CHECK_FALSE(gravifix::split_locked_fans(same, unlocked).has_value());  // not a wall vertex: refused
  CHECK(same.triangles == m.triangles);
  CHECK(unlocked.size() == 5);
  std::vector<uint8_t> locked = {1, 0, 0, 0, 0};
  const auto copies = gravifix::split_locked_fans(m, locked);
  REQUIRE(copies.has_value());
  REQUIRE(*copies == std::vector<uint32_t>{0});
  CHECK(m.vertex_count() == 6);
  CHECK(locked == std::vector<uint8_t>{1, 0, 0, 0, 0, 1});
  CHECK(m.triangles == std::vector<uint32_t>{0, 1, 2, 5, 3, 4});
  CHECK(std::vector<double>(m.positions.begin() + 15, m.positions.end()) == std::vector<double>{0, 0, 0});
  CHECK(std::vector<uint8_t>(m.colors.begin() + 20, m.colors.end()) == std::vector<uint8_t>{1, 2, 3, 4});
  const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(m);
  CHECK(d.nonmanifold_vertices == 0);
  CHECK(d.nonmanifold_edges == 0);
}

TEST_CASE("run: pieces cut at cell walls are simplified whatever fans their wall vertices have", "[run][fans]") {
  // Cut into 1000-face cells, the bunny has clusters and pieces where the surface leaves a cell
  // and comes back at one wall vertex. Such a piece was left at full resolution ("not manifold"),
  // and the global pass got 7567 vertices for its plan of 5000 (at 71M faces: 1.79M for 1.1M,
  // and the largest peak of the run grew with them).
  const std::string src = gftest::shared_file("stanford_bunny/reconstruction/bun_zipper.ply");
  if (!gftest::shared_present(src)) return;
  gftest::TempDir tmp;
  const Outcome o = run_in(tmp, "c1000", src, 1000, {2000, 500}, 100);
  CHECK(o.status.get("result") == "clean");
  const std::string log = gftest::read_bytes(o.dir + "/bun_zipper.log.jsonl");
  CHECK(occurrences(log, "\"pre_skipped_not_manifold\": true") == 0);
  const std::vector<double> rim_copies = json_numbers(log, "pre_rim_vertex_copies");
  double rim_total = 0;
  for (double c : rim_copies) rim_total += c;
  const std::vector<double> wall_copies = json_numbers(log, "wall_vertex_copies");
  const std::vector<double> not_manifold = json_numbers(log, "pieces_not_manifold");
  REQUIRE(wall_copies.size() == 1);  // the pieces pass ran
  REQUIRE(not_manifold.size() == 1);
  CHECK(not_manifold[0] == 0);
  CHECK(rim_total + wall_copies[0] > 0);  // the case arose
  // Each cluster's pre-simplification was guarded with the faces around its interior in view.
  const std::vector<double> context = json_numbers(log, "pre_context_faces");
  REQUIRE(!context.empty());
  CHECK(*std::min_element(context.begin(), context.end()) > 0);
  // The global pass gets its plan: max(1.1 x 2000, min(2.5 x 2000, what the budget holds)) = 5000.
  const std::vector<double> global_in = json_numbers(log, "input_vertices");
  REQUIRE(global_in.size() == 1);
  CHECK(global_in[0] <= 1.02 * 5000);
  for (const char* key : {"l2k", "l500"}) {
    INFO(key);
    const std::string v = o.status.get(key);
    CHECK(v.find("/r") == std::string::npos);  // no level needed a repair
  }
  CHECK(o.status.get("l2k").rfind("2000/", 0) == 0);
  CHECK(o.status.get("l500").rfind("500/", 0) == 0);
  if (o.result.clean_ok) {
    require_clean(o.clean.mesh);
    for (const char* level : {"bun_zipper_2K.ply", "bun_zipper_500.ply"}) {
      INFO(level);
      require_clean(gravifix::read_ply(o.dir + "/" + level).mesh);
    }
  }
}

TEST_CASE("run: levels are nested, keep original vertices and colours, and carry orig_index", "[run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("sherd.ply");
  gravifix::write_ply(in, sample_with_defects(80000, 5));
  const Outcome o = run_in(tmp, "out", in, 4000, {20000, 10000});
  REQUIRE(o.result.level_paths.size() == 2);
  for (const std::string& path : o.result.level_paths) check_level_vertices(path, o.clean.mesh);
}

TEST_CASE("run: bad input fails clearly and leaves nothing behind", "[run][errors]") {
  gftest::TempDir tmp;
  const std::string out = tmp.file("out");
  fs::create_directories(out);
  gravifix::RunOptions o;
  o.out_dir = out;
  SECTION("truncated body") {
    const std::string in = tmp.file("cut.ply");
    gravifix::write_ply(in, grid(20));
    std::string b = gftest::read_bytes(in);
    b.resize(b.size() - 100);
    gftest::write_bytes(in, b);
    CHECK_THROWS_AS(gravifix::run_pipeline(in, o), gravifix::PlyError);
  }
  SECTION("a point cloud") {
    const std::string in = tmp.file("points.ply");
    gravifix::IndexedMesh m = grid(5);
    m.triangles.clear();
    gravifix::write_ply(in, m);
    CHECK_THROWS_AS(gravifix::run_pipeline(in, o), gravifix::InputError);
  }
  // Faces in the header but no usable triangle: refused as `clean` refuses it (the run used to
  // write a 0-face clean mesh with result=partial, exit 4), with one cluster or many.
  const gravifix::IndexedMesh g = grid(20);
  std::vector<std::vector<double>> faces;
  std::string in, why;
  gftest::GenStyle binary;
  binary.enc = gftest::Enc::binary_le;
  SECTION("every face has 2 corners") {
    for (std::size_t f = 0; f < g.face_count(); ++f) faces.push_back({double(g.triangles[3 * f]), double(g.triangles[3 * f + 1])});
    in = tmp.file("short.ply"), why = std::to_string(g.face_count()) + " with fewer than 3 corners";
  }
  SECTION("every index is out of range") {
    for (std::size_t f = 0; f < g.face_count(); ++f)
      faces.push_back({double(g.triangles[3 * f]), double(g.triangles[3 * f + 1]), double(g.vertex_count() + f)});
    in = tmp.file("oob.ply"), why = std::to_string(g.face_count()) + " with a negative or out-of-range vertex index";
  }
  SECTION("every face has a corner at a NaN vertex") {
    std::vector<double> xyz = g.positions;
    for (std::size_t v = 0; v < g.vertex_count(); v += 2) xyz[3 * v] = std::nan("");
    for (std::size_t f = 0; f < g.face_count(); ++f) {
      const uint32_t* t = &g.triangles[3 * f];
      if (t[0] % 2 && t[1] % 2 && t[2] % 2) continue;  // no corner at an even (NaN) vertex
      faces.push_back({double(t[0]), double(t[1]), double(t[2])});
    }
    in = tmp.file("nan.ply"), why = std::to_string(faces.size()) + " triangles with a corner at a NaN/Inf vertex";
    gftest::write_bytes(in, gftest::make_ply(gftest::simple_mesh_elements(xyz, faces, "double"), binary));
  }
  if (!in.empty()) {
    if (!fs::exists(in)) gftest::write_bytes(in, gftest::make_ply(gftest::simple_mesh_elements(g.positions, faces, "double"), binary));
    for (uint64_t cluster_faces : {0u, 50u}) {
      o.cluster_faces = cluster_faces;
      INFO(in << ", clusters of " << cluster_faces << " faces");
      using Catch::Matchers::Contains;
      CHECK_THROWS_WITH(gravifix::run_pipeline(in, o), Contains(in) && Contains("no usable triangle") && Contains(why));
    }
  }
  CHECK(fs::is_empty(out));  // no outputs, no temporary files, no chunk folder
}

TEST_CASE("run: ascii, little- and big-endian encodings of one mesh give the same clean mesh", "[run]") {
  gftest::TempDir tmp;
  const gravifix::IndexedMesh m = sample_with_defects(20000, 9);
  std::vector<std::vector<double>> faces;
  for (std::size_t f = 0; f < m.face_count(); ++f)
    faces.push_back({double(m.triangles[3 * f]), double(m.triangles[3 * f + 1]), double(m.triangles[3 * f + 2])});
  const auto elements = gftest::simple_mesh_elements(m.positions, faces, "double");
  std::string reference;
  for (gftest::Enc enc : {gftest::Enc::binary_le, gftest::Enc::binary_be, gftest::Enc::ascii}) {
    gftest::GenStyle style;
    style.enc = enc;
    const std::string name = std::string("enc_") + gftest::format_name(enc);
    const std::string in = tmp.file(name + ".ply");
    gftest::write_bytes(in, gftest::make_ply(elements, style));
    INFO(name);
    const Outcome o = run_in(tmp, name, in, 1500, {}, 1u << 30);
    CHECK(o.result.clusters > 4);
    CHECK(o.result.clean_ok);
    const std::string bytes = gftest::read_bytes(o.result.clean_path);
    const std::string body = bytes.substr(bytes.find("end_header\n"));  // the header names the input
    if (reference.empty()) reference = body;
    else CHECK(body == reference);
  }
}

// Not in the CI suite (hidden tag): many seeds and cluster sizes, for hunting rare cases.
TEST_CASE("run: stress over seeds and cluster sizes", "[.][stress]") {
  gftest::TempDir tmp;
  for (uint64_t seed = 1; seed <= 16; ++seed)
    for (uint64_t cluster_faces : {1000u, 3000u, 9000u}) {
      const std::string in = tmp.file("s.ply");
      gravifix::write_ply(in, sample_with_defects(40000, seed));
      // GRAVIFIX_STRESS_KEEP=DIR keeps the inputs, to replay a failure with `gravifix run`.
      if (const char* keep = std::getenv("GRAVIFIX_STRESS_KEEP")) gravifix::write_ply(std::string(keep) + "/s" + std::to_string(seed) + ".ply", sample_with_defects(40000, seed));
      INFO("seed " << seed << ", clusters of " << cluster_faces << " faces");
      const Outcome o = run_in(tmp, "s" + std::to_string(seed) + "_" + std::to_string(cluster_faces), in, cluster_faces,
                               {5000});
      CHECK(o.result.clean_ok);
      CHECK(o.result.levels_ok);
      if (!o.result.clean_ok || !o.result.levels_ok) WARN(o.result.status);
    }
}

TEST_CASE("run: injected defects of every kind at several seeds through tiny clusters", "[run]") {
  gftest::TempDir tmp;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const std::string in = tmp.file("s.ply");
    gravifix::write_ply(in, sample_with_defects(40000, seed));
    INFO("seed " << seed);
    const Outcome one = run_in(tmp, "one" + std::to_string(seed), in, 0, {5000});
    const Outcome many = run_in(tmp, "many" + std::to_string(seed), in, 1000, {5000});
    CHECK(many.result.clusters >= 32);
    CHECK(one.result.clean_ok);
    CHECK(many.result.clean_ok);
    gftest::check_independently_clean(many.clean.mesh);
    CHECK(many.status.get("native") == one.status.get("native"));
  }
}

TEST_CASE("run: a thin plate's levels are made without crossings through clusters too", "[run][guard]") {
  // The clusters' pre-simplification and the global pass both push a thin plate's sides through
  // each other when unguarded (seen on a 4M-face plate: all three levels repaired). Both rerun
  // with the intersection guard where they made crossings, so no level needs the repair.
  gftest::TempDir tmp;
  const gravifix::IndexedMesh m = gravifix::make_thin_plate(100, 0.004, 8);
  const std::string in = tmp.file("plate.ply");
  gravifix::write_ply(in, m);
  const uint64_t v = m.vertex_count();
  for (uint64_t cluster_faces : {0u, 5000u}) {
    INFO("clusters of " << cluster_faces << " faces");
    const Outcome o = run_in(tmp, "c" + std::to_string(cluster_faces), in, cluster_faces, {v / 4, v / 10, v / 30, v / 100}, 10);
    INFO(o.result.log_text);
    CHECK(o.result.clean_ok);
    CHECK(o.result.levels_ok);
    CHECK(o.result.log_text.find("intersection guard") != std::string::npos);  // it was needed
    CHECK(o.result.log_text.find("repaired by the clean loop") == std::string::npos);
    REQUIRE(o.result.level_paths.size() == 4);
    for (const std::string& path : o.result.level_paths) check_level_vertices(path, o.clean.mesh);
  }
}

TEST_CASE("run: the plan comes from the budget and the input, not the thread count", "[run][plan]") {
  // The 27M-face sample (13.4M vertices) at the default budget: clusters of about 0.70M faces,
  // 39 of them, 2 in flight (docs/run.md, stage 1).
  gravifix::RunOptions opt;
  opt.threads = 2;
  const gravifix::RunPlan p = gravifix::plan_run(13400000, 27000000, opt);
  CHECK(p.cluster_faces == 698106);
  CHECK(p.clusters == 39);
  CHECK(p.in_flight == 2);
  // The targets' largest under the vertex count sizes the global pass: 2.5x it, as far as 60 %
  // of the budget holds at 500 B per vertex (966K here), never under 1.1x it.
  CHECK(p.largest_target == 1000000);
  CHECK(p.global_keep(39) == 1100000);
  CHECK(p.global_keep(1) == 0);  // a single cluster: no pre-simplification
  CHECK(p.cluster_plan(39).keep_ratio == Approx(1100000.0 / 13400000));
  CHECK(p.cluster_plan(1).keep_ratio == 1.0);
  for (unsigned threads : {1u, 32u}) {
    opt.threads = threads;
    const gravifix::RunPlan q = gravifix::plan_run(13400000, 27000000, opt);
    CHECK(q.cluster_faces == p.cluster_faces);
    CHECK(q.clusters == p.clusters);
    CHECK(q.in_flight == std::min(threads, 2u));
  }
  // --cluster-faces overrides the budget's size, and the verification then uses as many cells.
  opt.cluster_faces = 1000000;
  const gravifix::RunPlan f = gravifix::plan_run(13400000, 27000000, opt);
  CHECK(f.clusters == 27);
  CHECK(f.verify_cells(26000000, 27) == 27);
}
