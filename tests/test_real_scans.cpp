// The real scans in ../shared/data, read in place (never copied into the repo). Every expected
// number below is from shared/data/README.md: header V/F, encoding, colour, point-cloud status,
// and the "measured" defect counts where the README's definition is diagnose's (components through
// shared vertices; non-manifold vertex = faces in more than one edge-connected fan; boundary loops
// = connected groups of boundary edges). Skipped with a warning when the folder is absent.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "mesh/diagnose.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "shared_data.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using gravifix::PlyData;
using gravifix::PlyFormat;

namespace {

constexpr int64_t na = -1;  // the README states no number

bool shared_data_present() { return gftest::shared_folder_present(); }

enum class Colour { none, grey, rgb };

struct Scan {
  std::string path;
  uint64_t V = 0, F = 0;         // header counts (F = 0 with has_face false: no face element)
  PlyFormat format = PlyFormat::ascii;
  Colour colour = Colour::none;
  bool normals = false;
  bool has_face = true;          // a face element exists
  // README "measured" counts.
  int64_t boundary_loops = na, boundary_edges = na, nonmanifold_edges = na, nonmanifold_vertices = na,
          duplicate_faces = na, unreferenced = na, components = na;
  int64_t euler = INT64_MIN;     // where the README gives closed / genus
  bool no_defects = false;       // README: "no defects found"
  int64_t distinct_rgb = na;     // README colour notes
  int max_channel = -1;
};

Scan scan(std::string path, uint64_t V, uint64_t F, PlyFormat format, Colour colour, bool normals, bool has_face) {
  Scan s;
  s.path = std::move(path);
  s.V = V;
  s.F = F;
  s.format = format;
  s.colour = colour;
  s.normals = normals;
  s.has_face = has_face;
  return s;
}

constexpr PlyFormat ascii = PlyFormat::ascii;
constexpr PlyFormat ble = PlyFormat::binary_little_endian;
constexpr PlyFormat bbe = PlyFormat::binary_big_endian;

std::vector<Scan> meshes() {
  std::vector<Scan> s;
  // Stanford reconstructions: "5 holes in the bottom"; genus 0 with 5 boundary circles gives
  // euler = 2 - 2g - b = -3.
  s.push_back(scan("stanford_bunny/reconstruction/bun_zipper.ply", 35947, 69451, ascii, Colour::none, false, true));
  s.back().boundary_loops = 5, s.back().boundary_edges = 223, s.back().unreferenced = 1113;
  s.back().components = 1, s.back().nonmanifold_edges = 0, s.back().euler = -3;
  s.push_back(scan("stanford_bunny/reconstruction/bun_zipper_res2.ply", 8171, 16301, ascii, Colour::none, false, true));
  s.back().boundary_loops = 5, s.back().nonmanifold_edges = 150, s.back().duplicate_faces = 87;
  s.back().unreferenced = 25;
  s.push_back(scan("stanford_bunny/reconstruction/bun_zipper_res3.ply", 1889, 3851, ascii, Colour::none, false, true));
  s.back().boundary_loops = 4, s.back().nonmanifold_edges = 141, s.back().duplicate_faces = 83;
  s.back().nonmanifold_vertices = 4, s.back().unreferenced = 2;
  s.push_back(scan("stanford_bunny/reconstruction/bun_zipper_res4.ply", 453, 948, ascii, Colour::none, false, true));
  s.back().boundary_loops = 4, s.back().nonmanifold_edges = 70, s.back().duplicate_faces = 40;
  s.back().nonmanifold_vertices = 4;
  s.push_back(scan("stanford_bunny/variants/bun000_triangulated_vcg.ply", 40256, 79312, ble, Colour::none, true, true));
  s.back().boundary_loops = 3, s.back().boundary_edges = 1186, s.back().nonmanifold_vertices = 4;
  s.back().unreferenced = 11;
  // 3DHOP.
  s.push_back(scan("3dhop/gargo.ply", 25002, 50000, ble, Colour::grey, true, true));
  s.back().components = 1, s.back().euler = 2, s.back().no_defects = true, s.back().distinct_rgb = 246;
  s.push_back(scan("3dhop/mesh_vc.ply", 25002, 50000, ble, Colour::rgb, true, true));
  s.back().no_defects = true, s.back().distinct_rgb = 129;
  s.push_back(scan("3dhop/laurana.ply", 25160, 50000, ble, Colour::grey, true, true));
  s.back().boundary_loops = 1, s.back().boundary_edges = 318, s.back().components = 1;
  s.push_back(scan("3dhop/pc.ply", 129460, 0, ble, Colour::grey, true, true));  // element face 0
  // MeshLab samples.
  s.push_back(scan("meshlab_sample/Laurana50k.ply", 27861, 49954, ble, Colour::grey, false, true));
  s.back().unreferenced = 2735, s.back().boundary_loops = 4, s.back().boundary_edges = 302;
  s.back().components = 1, s.back().max_channel = 153;
  s.push_back(scan("meshlab_sample/laurana500.ply", 266, 494, ascii, Colour::none, false, true));
  s.back().boundary_loops = 1, s.back().unreferenced = 7;
  s.push_back(scan("meshlab_sample/many_small_holes.ply", 2004, 3524, ble, Colour::rgb, false, true));
  s.back().boundary_loops = 32, s.back().boundary_edges = 556, s.back().nonmanifold_vertices = 6;
  s.back().components = 1, s.back().distinct_rgb = 852;
  s.push_back(scan("meshlab_sample/non_manif_hole.ply", 432, 755, ble, Colour::none, false, true));
  s.back().boundary_loops = 2, s.back().boundary_edges = 119, s.back().nonmanifold_vertices = 5;
  s.push_back(scan("meshlab_sample/screwdriver.ply", 6789, 13574, bbe, Colour::none, false, true));
  s.back().euler = 2, s.back().no_defects = true;  // "closed, genus 0, no defects found"
  s.push_back(scan("meshlab_sample/rangemaps/lato000.ply", 44461, 86766, ble, Colour::none, false, true));
  s.back().components = 9, s.back().boundary_loops = 18, s.back().boundary_edges = 1774;
  s.back().nonmanifold_vertices = 2, s.back().unreferenced = 192;
  s.push_back(scan("meshlab_sample/rangemaps/lato180.ply", 44716, 84635, ble, Colour::none, false, true));
  s.back().components = 27, s.back().boundary_loops = 49, s.back().boundary_edges = 4009;
  s.back().nonmanifold_vertices = 18, s.back().unreferenced = 394;
  // Raw range scans: vertex + range_grid, no face element.
  const std::pair<const char*, uint64_t> range[] = {
      {"bun000", 40256}, {"bun045", 40097}, {"bun090", 30379}, {"bun180", 40251}, {"bun270", 31701},
      {"bun315", 35336}, {"chin", 37738},   {"ear_back", 32193}, {"top2", 38298}, {"top3", 36023}};
  for (const auto& [n, v] : range)
    s.push_back(scan(std::string("stanford_bunny/data/") + n + ".ply", v, 0, ascii, Colour::none, false, false));
  s.push_back(scan("stanford_bunny/variants/bun315_crlf.ply", 35336, 0, ascii, Colour::none, false, false));
  return s;
}

const char* name_of(Colour c) { return c == Colour::none ? "none" : c == Colour::grey ? "grey" : "rgb"; }

void check_scan(const Scan& s) {
  const std::string path = gftest::shared_file(s.path);
  PlyData d = gravifix::read_ply(path);
  const gravifix::PlyHeader& h = d.header;

  // Header.
  CHECK(h.format == s.format);
  REQUIRE(h.element("vertex") != nullptr);
  CHECK(h.element("vertex")->count == s.V);
  CHECK(d.stats.has_face_element == s.has_face);
  if (s.has_face) {
    REQUIRE(h.element("face") != nullptr);
    CHECK(h.element("face")->count == s.F);
  } else {
    CHECK(h.element("face") == nullptr);
  }
  CHECK(d.mesh.vertex_count() == s.V);
  CHECK(d.mesh.face_count() == s.F);  // all of these files are triangles only
  CHECK(d.stats.has_normals == s.normals);

  // "None of the files has exact duplicate vertex positions, NaNs, out-of-range indices or
  // zero-area triangles."
  CHECK(d.stats.invalid_faces == 0);
  CHECK(d.stats.nonfinite_vertices == 0);
  CHECK(d.stats.faces_too_short == 0);
  CHECK(d.stats.polygons_triangulated == 0);

  // Colour.
  CHECK(d.stats.has_colors == (s.colour != Colour::none));
  CHECK(d.mesh.has_colors() == (s.colour != Colour::none));
  if (s.colour != Colour::none && d.mesh.colors.size() == 4 * s.V) {
    std::set<std::tuple<int, int, int>> distinct;
    bool grey = true, opaque = true;
    int max_channel = 0;
    for (std::size_t i = 0; i < s.V; ++i) {
      const uint8_t* c = &d.mesh.colors[4 * i];
      distinct.insert({c[0], c[1], c[2]});
      grey = grey && c[0] == c[1] && c[1] == c[2];
      opaque = opaque && c[3] == 255;
      max_channel = std::max({max_channel, int(c[0]), int(c[1]), int(c[2])});
    }
    INFO("colour " << name_of(s.colour) << ", " << distinct.size() << " distinct");
    CHECK(grey == (s.colour == Colour::grey));
    CHECK(opaque);  // every colour file here has alpha 255 throughout
    if (s.distinct_rgb != na) CHECK(static_cast<int64_t>(distinct.size()) == s.distinct_rgb);
    if (s.max_channel >= 0) CHECK(max_channel == s.max_channel);
  }

  // Diagnosis.
  gravifix::MeshDiagnosis g = gravifix::diagnose_mesh(d.mesh);
  CHECK(g.vertices == s.V);
  CHECK(g.faces == s.F);
  CHECK(g.duplicate_vertices == 0);
  CHECK(g.invalid_vertices == 0);
  CHECK(g.degenerate_faces - g.repeated_index_faces == 0);  // no zero-area triangles
  if (s.F == 0) {
    CHECK(g.unreferenced_vertices == s.V);  // a point cloud: no vertex is used
    CHECK(g.shells == 0);
    CHECK(g.boundary_edges == 0);
  }
  auto expect = [](const char* what, uint64_t got, int64_t readme) {
    if (readme == na) return;
    INFO(what << ": diagnose " << got << ", README " << readme);
    CHECK(static_cast<int64_t>(got) == readme);
  };
  expect("boundary loops", g.boundary_loops, s.boundary_loops);
  expect("boundary edges", g.boundary_edges, s.boundary_edges);
  expect("non-manifold edges", g.nonmanifold_edges, s.nonmanifold_edges);
  expect("non-manifold vertices", g.nonmanifold_vertices, s.nonmanifold_vertices);
  expect("duplicate faces", g.duplicate_faces, s.duplicate_faces);
  expect("unreferenced vertices", g.unreferenced_vertices, s.unreferenced);
  expect("components", g.shells, s.components);
  if (s.euler != INT64_MIN) CHECK(g.euler_characteristic == s.euler);
  if (s.no_defects) {
    CHECK(g.boundary_edges == 0);  // "closed"
    CHECK(g.boundary_loops == 0);
    CHECK(g.nonmanifold_edges == 0);
    CHECK(g.nonmanifold_vertices == 0);
    CHECK(g.inconsistent_edges == 0);
    CHECK(g.degenerate_faces == 0);
    CHECK(g.duplicate_faces == 0);
    CHECK(g.unreferenced_vertices == 0);
  }
}

}  // namespace

TEST_CASE("real scans: header, colour and README counts", "[real]") {
  if (!shared_data_present()) return;
  for (const Scan& s : meshes()) {
    DYNAMIC_SECTION(s.path) { check_scan(s); }
  }
}

TEST_CASE("real scans: raw range scans are point clouds with a range_grid", "[real]") {
  if (!shared_data_present()) return;
  for (const char* n : {"bun000", "bun045", "bun090", "bun180", "bun270", "bun315", "chin", "ear_back", "top2",
                        "top3"}) {
    INFO(n);
    gravifix::PlyHeader h = gravifix::read_ply_header(gftest::shared_file(std::string("stanford_bunny/data/") + n + ".ply"));
    REQUIRE(h.element("range_grid") != nullptr);
    CHECK(h.element("range_grid")->count == 204800);
    CHECK(h.element_index("range_grid") > h.element_index("vertex"));
    CHECK(h.element("face") == nullptr);
    // obj_info lines are kept as comments, verbatim after the keyword.
    CHECK(std::find(h.comments.begin(), h.comments.end(), "is_cyberware_data 1") != h.comments.end());
    CHECK(std::find(h.comments.begin(), h.comments.end(), "num_cols 512") != h.comments.end());
  }
}

TEST_CASE("real scans: CRLF copy of bun315 reads the same as the LF one", "[real]") {
  if (!shared_data_present()) return;
  PlyData lf = gravifix::read_ply(gftest::shared_file("stanford_bunny/data/bun315.ply"));
  PlyData crlf = gravifix::read_ply(gftest::shared_file("stanford_bunny/variants/bun315_crlf.ply"));
  CHECK(lf.header.header_lines == crlf.header.header_lines);
  CHECK(lf.mesh.vertex_count() == 35336);
  CHECK(lf.mesh.positions == crlf.mesh.positions);
}

TEST_CASE("real scans: the spill path gives the same mesh", "[real]") {
  if (!shared_data_present()) return;
  gftest::TempDir spill;
  gravifix::ReadOptions o;
  o.ascii_spill_bytes = 0;
  o.temp_dir = spill.path().string();
  for (const char* p : {"stanford_bunny/reconstruction/bun_zipper.ply", "meshlab_sample/laurana500.ply",
                        "stanford_bunny/variants/bun315_crlf.ply"}) {
    INFO(p);
    PlyData direct = gravifix::read_ply(gftest::shared_file(p));
    PlyData spilled = gravifix::read_ply(gftest::shared_file(p), o);
    CHECK_FALSE(direct.stats.spilled);
    CHECK(spilled.stats.spilled);
    CHECK(direct.mesh.positions == spilled.mesh.positions);
    CHECK(direct.mesh.triangles == spilled.mesh.triangles);
    CHECK(direct.mesh.quality == spilled.mesh.quality);
  }
  CHECK(spill.entries().empty());
}

TEST_CASE("real scans: quality of many_small_holes", "[real]") {
  if (!shared_data_present()) return;
  PlyData d = gravifix::read_ply(gftest::shared_file("meshlab_sample/many_small_holes.ply"));
  CHECK(d.mesh.quality.size() == 2004);
}

TEST_CASE("real scans: write and read back gargo and screwdriver", "[real]") {
  if (!shared_data_present()) return;
  gftest::TempDir tmp;
  for (const char* p : {"3dhop/gargo.ply", "meshlab_sample/screwdriver.ply"}) {
    INFO(p);
    PlyData a = gravifix::read_ply(gftest::shared_file(p));
    std::string out = tmp.file("copy.ply");
    gravifix::write_ply(out, a.mesh);
    PlyData b = gravifix::read_ply(out);
    REQUIRE(a.mesh.positions.size() == b.mesh.positions.size());
    CHECK(std::memcmp(a.mesh.positions.data(), b.mesh.positions.data(), a.mesh.positions.size() * sizeof(double)) ==
          0);
    CHECK(a.mesh.colors == b.mesh.colors);
    CHECK(a.mesh.triangles == b.mesh.triangles);
  }
  CHECK(tmp.entries() == std::vector<std::string>{"copy.ply"});
}

TEST_CASE("real scans: pond.0.ply is 69 bytes short", "[real]") {
  if (!shared_data_present()) return;
  const std::string path = gftest::shared_file("assimp_testmodels/pond.0.ply");
  // The header itself is fine.
  gravifix::PlyHeader h = gravifix::read_ply_header(path);
  REQUIRE(h.element("vertex") != nullptr);
  CHECK(h.element("vertex")->count == 70051);
  CHECK(h.element("face") == nullptr);
  CHECK(h.format == PlyFormat::binary_little_endian);
  // 70,051 records of 31 bytes = 2,171,581 bytes declared, 2,171,512 present.
  try {
    gravifix::read_ply(path);
    FAIL("pond.0.ply read without error");
  } catch (const gravifix::PlyError& e) {
    CHECK_THAT(std::string(e.what()), Contains("pond.0.ply") && Contains("byte"));
  }
}
