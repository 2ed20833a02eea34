// `gravifix clean`, run as a process (GRAVIFIX_BINARY) on files in a temporary folder: the files
// it writes, its exit codes, its messages, and what it leaves behind when the input is bad.
#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "mesh/diagnose.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/status_string.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "gravifix_process.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

using Run = gftest::GravifixRun;

gravifix::IndexedMesh sample(bool defects) {
  gravifix::ScanSampleOptions o;
  o.rows = 40;
  o.cols = 80;
  o.holes = 3;
  o.defects = defects;
  o.seed = 5;
  return gravifix::make_scan_sample(o);
}

bool has_tmp_file(const std::vector<std::string>& names) {
  for (const auto& n : names)
    if (n.find(".tmp") != std::string::npos) return true;
  return false;
}

/// The status string on the "status: " line of a text log.
std::string status_line(const std::string& text) {
  const std::size_t at = text.find("status: GFX1");
  if (at == std::string::npos) return "";
  const std::size_t start = at + std::string("status: ").size();
  return text.substr(start, text.find('\n', start) - start);
}

using Coord = std::array<double, 3>;

Coord coord(const gravifix::IndexedMesh& m, std::size_t v) {
  return {m.positions[3 * v] + 0.0, m.positions[3 * v + 1] + 0.0, m.positions[3 * v + 2] + 0.0};
}

}  // namespace

TEST_CASE("cli clean: writes X_clean.ply and X_clean.log next to the input", "[cli]") {
  gftest::TempDir dir;
  const gravifix::IndexedMesh in = sample(true);
  gravifix::write_ply(dir.file("X.ply"), in);
  const Run r = gftest::run_gravifix_line("clean X.ply", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 0);
  CHECK(dir.entries() == std::vector<std::string>{"X.ply", "X_clean.log", "X_clean.ply"});
  CHECK_FALSE(has_tmp_file(dir.entries()));

  // The status line, on stdout and in the log, parses and says clean.
  const std::string status = status_line(r.out);
  REQUIRE_FALSE(status.empty());
  const gravifix::StatusString s = gravifix::parse_status_string(status);
  CHECK(s.get("result") == "clean");
  CHECK(s.before_after("shells") == std::pair<uint64_t, uint64_t>{2, 1});
  const std::string log = gftest::read_bytes(dir.file("X_clean.log"));
  CHECK(status_line(log) == status);
  CHECK_THAT(log, Contains("X.ply"));
  CHECK_THAT(log, Contains("result: clean"));

  // The output: binary little endian, colour, the `filled` face property; readable and clean.
  const gravifix::PlyHeader h = gravifix::read_ply_header(dir.file("X_clean.ply"));
  CHECK(h.format == gravifix::PlyFormat::binary_little_endian);
  REQUIRE(h.element("vertex") != nullptr);
  REQUIRE(h.element("face") != nullptr);
  for (const char* p : {"red", "green", "blue"}) CHECK(h.element("vertex")->find(p) >= 0);
  CHECK(h.element("face")->find("filled") >= 0);
  const gravifix::PlyData out = gravifix::read_ply(dir.file("X_clean.ply"));
  REQUIRE(out.mesh.face_count() > 0);
  CHECK(out.stats.has_colors);
  REQUIRE(out.mesh.colors.size() == 4 * out.mesh.vertex_count());
  CHECK(out.mesh.face_flags.size() == out.mesh.face_count());
  std::size_t filled = 0;
  for (uint8_t f : out.mesh.face_flags) filled += f & 1;
  CHECK(filled > 0);                                 // the defects' sites were patched
  CHECK(filled < out.mesh.face_count() / 20);        // and only they
  const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(out.mesh);
  CHECK(d.shells == 1);
  CHECK(d.boundary_loops == 3);
  CHECK(d.nonmanifold_edges == 0);
  CHECK(d.nonmanifold_vertices == 0);
  CHECK(d.degenerate_faces == 0);
  CHECK(d.duplicate_vertices == 0);
  CHECK(d.duplicate_faces == 0);
  CHECK(d.inconsistent_edges == 0);
  CHECK(gravifix::find_self_intersections(out.mesh).pairs.empty());
  CHECK(s.before_after("v").second == out.mesh.vertex_count());
  CHECK(s.before_after("f").second == out.mesh.face_count());
  // Every output vertex is an input vertex, with its colour.
  std::map<Coord, std::array<uint8_t, 4>> colour;
  for (std::size_t v = 0; v < in.vertex_count(); ++v)
    colour[coord(in, v)] = {in.colors[4 * v], in.colors[4 * v + 1], in.colors[4 * v + 2], in.colors[4 * v + 3]};
  std::size_t unknown = 0, recoloured = 0;
  for (std::size_t v = 0; v < out.mesh.vertex_count(); ++v) {
    auto it = colour.find(coord(out.mesh, v));
    if (it == colour.end()) {
      ++unknown;
      continue;
    }
    for (int k = 0; k < 4; ++k) recoloured += it->second[std::size_t(k)] != out.mesh.colors[4 * v + std::size_t(k)];
  }
  CHECK(unknown == 0);
  CHECK(recoloured == 0);
}

TEST_CASE("cli clean and run: 32-bit integer coordinates are written exactly as double", "[cli]") {
  // x = 2^24 + 1 has no float: written as float it became 2^24, two vertices coincided and two
  // faces collapsed in the file while the in-memory checks said clean.
  gftest::TempDir dir;
  std::string ply = "ply\nformat ascii 1.0\nelement vertex 6\nproperty int x\nproperty int y\nproperty int z\n"
                    "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
  const int x0 = 16777216;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) ply += std::to_string(x0 + i) + " " + std::to_string(j) + " 0\n";
  ply += "3 0 1 4\n3 0 4 3\n3 1 2 5\n3 1 5 4\n";
  gftest::write_bytes(dir.file("I.ply"), ply);
  const Run c = gftest::run_gravifix_line("clean I.ply --quiet", dir.path().string());
  INFO("stdout:\n" << c.out << "\nstderr:\n" << c.err);
  CHECK(c.exit_code == 0);
  const Run r = gftest::run_gravifix_line("run I.ply --out R --quiet --min-vertices 3", dir.path().string());
  INFO("run stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 0);
  for (const std::string& path : {dir.file("I_clean.ply"), dir.file("R/I_clean.ply")}) {
    INFO(path);
    const gravifix::PlyHeader h = gravifix::read_ply_header(path);
    REQUIRE(h.element("vertex") != nullptr);
    CHECK(h.element("vertex")->properties[0].type == gravifix::PlyScalar::float64);
    const gravifix::PlyData out = gravifix::read_ply(path);
    REQUIRE(out.mesh.vertex_count() == 6);
    std::vector<double> xs;
    for (std::size_t v = 0; v < 6; ++v) xs.push_back(out.mesh.positions[3 * v]);
    std::sort(xs.begin(), xs.end());
    CHECK(xs == std::vector<double>{x0, x0, x0 + 1.0, x0 + 1.0, x0 + 2.0, x0 + 2.0});
    const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(out.mesh);
    CHECK(d.duplicate_vertices == 0);
    CHECK(d.degenerate_faces == 0);
  }
}

TEST_CASE("cli clean: -o, --log-json and --quiet", "[cli]") {
  gftest::TempDir dir;
  gravifix::write_ply(dir.file("scan.ply"), sample(false));
  const Run r = gftest::run_gravifix_line("clean scan.ply -o fixed.ply --log-json report.json --quiet", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 0);
  CHECK(dir.entries() == std::vector<std::string>{"fixed.log", "fixed.ply", "report.json", "scan.ply"});
  // --quiet: the status string alone, one line.
  REQUIRE_FALSE(r.out.empty());
  CHECK(r.out.back() == '\n');
  CHECK(r.out.find('\n') == r.out.size() - 1);
  const std::string status = r.out.substr(0, r.out.size() - 1);
  CHECK_THAT(status, StartsWith("GFX1;"));
  CHECK(gravifix::parse_status_string(status).get("result") == "clean");
  const std::string json = gftest::read_bytes(dir.file("report.json"));
  CHECK_THAT(json, Contains("\"status\": \"" + status + "\""));
  CHECK_THAT(json, Contains("\"success\": true"));
  CHECK_THAT(json, Contains("\"input_file\": \"scan.ply\""));
  CHECK(status_line(gftest::read_bytes(dir.file("fixed.log"))) == status);
  CHECK(gravifix::read_ply(dir.file("fixed.ply")).mesh.face_count() > 0);
}

TEST_CASE("cli clean: a corrupt PLY exits 2, names the file and leaves nothing behind", "[cli]") {
  gftest::TempDir dir;
  SECTION("truncated binary body") {
    gravifix::write_ply(dir.file("broken.ply"), sample(false));
    std::string bytes = gftest::read_bytes(dir.file("broken.ply"));
    bytes.resize(bytes.size() / 2);
    gftest::write_bytes(dir.file("broken.ply"), bytes);
  }
  SECTION("ascii garbage") {
    gftest::write_bytes(dir.file("broken.ply"),
                        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n");
  }
  SECTION("not a PLY at all") { gftest::write_bytes(dir.file("broken.ply"), "solid cube\nfacet normal 0 0 1\n"); }
  SECTION("a point cloud (no faces)") {
    gftest::write_bytes(dir.file("broken.ply"),
                        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  }
  const Run r = gftest::run_gravifix_line("clean broken.ply", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Contains("broken.ply"));
  CHECK(dir.entries() == std::vector<std::string>{"broken.ply"});
  CHECK_FALSE(has_tmp_file(dir.entries()));
}

TEST_CASE("cli clean: faces but no usable triangle exit 2, say why and leave nothing behind", "[cli]") {
  gftest::TempDir dir;
  // An ascii PLY of 4 vertices (the last one given) and the 2 faces given.
  auto write = [&](const std::string& last_vertex, const std::string& faces) {
    gftest::write_bytes(dir.file("bad.ply"),
                        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 0 0\n0 1 0\n" + last_vertex + "\n" + faces);
  };
  std::string why;
  SECTION("every face has 2 corners") {
    write("1 1 1", "2 0 1\n2 1 2\n");
    why = "2 with fewer than 3 corners";
  }
  SECTION("every face is at a NaN vertex") {
    // The point-cloud message said "no faces"; a 0-face clean mesh was written with exit 4.
    write("nan 1 1", "3 0 1 3\n3 1 2 3\n");
    why = "2 triangles with a corner at a NaN/Inf vertex";
  }
  const Run r = gftest::run_gravifix_line("clean bad.ply", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Contains("bad.ply: no usable triangle in its 2 face records") && Contains(why));
  CHECK(dir.entries() == std::vector<std::string>{"bad.ply"});
}

TEST_CASE("cli clean: a missing input exits 2 and names it", "[cli]") {
  gftest::TempDir dir;
  const Run r = gftest::run_gravifix_line("clean nowhere.ply", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Contains("nowhere.ply"));
  CHECK(dir.entries().empty());
}

TEST_CASE("cli clean: a result that fails a check exits 4 but is still written", "[cli]") {
  // No loop iterations: the sample's piercing triangle stays, so verification fails.
  gftest::TempDir dir;
  gravifix::write_ply(dir.file("X.ply"), sample(true));
  const Run r = gftest::run_gravifix_line("clean X.ply --max-iterations 0 --quiet", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 4);
  CHECK_THAT(r.err, Contains("X.ply"));
  CHECK(dir.entries() == std::vector<std::string>{"X.ply", "X_clean.log", "X_clean.ply"});
  const gravifix::StatusString s = gravifix::parse_status_string(r.out.substr(0, r.out.find('\n')));
  CHECK(s.get("result") == "partial");
  CHECK_THAT(gftest::read_bytes(dir.file("X_clean.log")), Contains("PARTIAL"));
  CHECK(gravifix::read_ply(dir.file("X_clean.ply")).mesh.face_count() > 0);
}

TEST_CASE("cli clean: bad command lines exit 1", "[cli]") {
  gftest::TempDir dir;
  gravifix::write_ply(dir.file("X.ply"), sample(false));
  CHECK(gftest::run_gravifix_line("clean", dir.path().string()).exit_code == 1);
  CHECK(gftest::run_gravifix_line("clean X.ply --bogus", dir.path().string()).exit_code == 1);
  CHECK(gftest::run_gravifix_line("clean X.ply -o", dir.path().string()).exit_code == 1);
  CHECK(dir.entries() == std::vector<std::string>{"X.ply"});
}

TEST_CASE("cli diagnose: the table has a header for every column, the CSV the same columns", "[cli]") {
  gftest::TempDir dir;
  std::filesystem::copy_file(gftest::data_file("bowtie.ply"), dir.file("bowtie.ply"));
  auto lines = [](const std::string& text) {
    std::vector<std::string> l;
    std::istringstream in(text);
    for (std::string x; std::getline(in, x);) l.push_back(x);
    return l;
  };
  const Run table = gftest::run_gravifix_line("diagnose bowtie.ply", dir.path());
  INFO(table.out << table.err);
  REQUIRE(table.exit_code == 0);
  const auto t = lines(table.out);
  REQUIRE(t.size() >= 2);
  // The data row ends with an empty `other` cell here, so it has one word fewer than the header.
  const auto head = gftest::words(t[0]), row = gftest::words(t[1]);
  CHECK(head.front() == "file");
  CHECK(head.back() == "other");
  CHECK(row.size() + 1 == head.size());
  CHECK(std::find(head.begin(), head.end(), "wshells") != head.end());
  const Run csv = gftest::run_gravifix_line("diagnose --csv bowtie.ply", dir.path());
  REQUIRE(csv.exit_code == 0);
  const auto c = lines(csv.out);
  REQUIRE(c.size() >= 2);
  // CSV: file, ok, error, then one column per table column after `file`.
  CHECK(std::count(c[0].begin(), c[0].end(), ',') == static_cast<long>(head.size()) + 1);
}

TEST_CASE("cli compare: unreferenced and NaN vertices are no samples; no usable face exits 2", "[cli][compare]") {
  gftest::TempDir dir;
  const gravifix::IndexedMesh a = sample(false);
  gravifix::IndexedMesh b = a;
  const auto n = static_cast<uint32_t>(b.vertex_count());
  b.positions.insert(b.positions.end(), {0.0, 0.0, 1000.0});  // unreferenced, far away
  b.positions.insert(b.positions.end(), {std::nan(""), 0.0, 0.0});
  b.triangles.insert(b.triangles.end(), {0, 1, n + 1});  // a face at the NaN vertex
  if (b.has_colors()) b.colors.resize(4 * b.vertex_count(), 255);
  gravifix::write_ply(dir.file("a.ply"), a);
  gravifix::write_ply(dir.file("b.ply"), b);
  for (const char* args : {"compare a.ply b.ply", "compare b.ply a.ply"}) {
    const Run r = gftest::run_gravifix_line(args, dir.path().string());
    INFO(args << "\nstdout:\n" << r.out << "\nstderr:\n" << r.err);
    CHECK(r.exit_code == 0);
    // Was "hausdorff 1000" (or inf), and b's diagonal counted the far vertex.
    const std::size_t at = r.out.find("hausdorff ");
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(r.out.substr(at + 10)) < 1e-9);
    CHECK_THAT(r.out, !Contains("inf") && !Contains("nan"));
  }
  gravifix::IndexedMesh nan_only;
  nan_only.positions = {0, 0, 0, 1, 0, 0, std::nan(""), 1, 0};
  nan_only.triangles = {0, 1, 2};
  gravifix::write_ply(dir.file("nan_only.ply"), nan_only);
  const Run r = gftest::run_gravifix_line("compare a.ply nan_only.ply", dir.path().string());
  INFO("stdout:\n" << r.out << "\nstderr:\n" << r.err);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Contains("nan_only.ply") && Contains("NaN/Inf"));
}
