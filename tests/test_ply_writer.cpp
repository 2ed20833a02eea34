// Tests for src/stream/ply_writer: bit-identical round trips (binary and ascii, float and double),
// the optional properties, the header it writes, and the atomic rename (no half-written file, no
// leftover temp file, IoError for an unwritable destination).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "mesh/diagnose.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using gravifix::IndexedMesh;
using gravifix::PlyData;
using gravifix::PlyFormat;
using gravifix::PlyScalar;
using gravifix::read_ply;
using gravifix::write_ply;
using gravifix::write_ply_ascii;
using gravifix::WriteOptions;

namespace {

using Writer = void (*)(const std::string&, const IndexedMesh&, const WriteOptions&);

/// Bit equality, so that -0.0 vs 0.0 and NaN payloads count as differences.
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

/// A mesh whose coordinates are floats (as read from a float PLY), with awkward values: -0, a
/// denormal, the largest float, values with 9 significant digits.
IndexedMesh float_mesh(std::size_t vertices, std::size_t faces, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-1000.f, 1000.f);
  IndexedMesh m;
  for (std::size_t i = 0; i < 3 * vertices; ++i) m.positions.push_back(static_cast<double>(coord(rng)));
  const float special[] = {-0.0f, 1e-40f, std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest(),
                           0.1f,  1.0f / 3.0f, std::numeric_limits<float>::min(), 16777217.0f};
  for (std::size_t i = 0; i < std::size(special) && i < m.positions.size(); ++i)
    m.positions[i] = static_cast<double>(special[i]);
  for (std::size_t i = 0; i < vertices; ++i)
    for (int k = 0; k < 4; ++k) m.colors.push_back(static_cast<uint8_t>(rng() & 0xFF));
  std::uniform_int_distribution<uint32_t> index(0, static_cast<uint32_t>(vertices - 1));
  for (std::size_t f = 0; f < faces; ++f)
    for (int k = 0; k < 3; ++k) m.triangles.push_back(index(rng));
  return m;
}

/// Coordinates that need all 53 bits.
IndexedMesh double_mesh() {
  IndexedMesh m;
  m.positions = {0.1, 1.0 / 3.0, 3.141592653589793, -0.0, 1e-300, 5e-324, 1e300, -2.0 / 3.0, 123456789.123456789,
                 std::nextafter(1.0, 2.0), -1e-17, 0.7};
  m.triangles = {0, 1, 2, 0, 2, 3, 3, 2, 1};
  m.double_precision = true;
  return m;
}

/// The face property holding IndexedMesh::face_flags: ply_writer.hpp documents "property uchar
/// flags"; the writer now names it "filled" (MeshLab reads "flags" as its own face flags).
int face_flag_property(const gravifix::PlyElement& face) {
  int i = face.find("filled");
  return i >= 0 ? i : face.find("flags");
}

void check_same_mesh(const IndexedMesh& expected, const IndexedMesh& got) {
  CHECK(same_bits(expected.positions, got.positions));
  CHECK(got.double_precision == expected.double_precision);
  CHECK(got.colors == expected.colors);
  CHECK(got.triangles == expected.triangles);
}

}  // namespace

TEST_CASE("writer: float coordinates round trip bit for bit", "[ply][writer]") {
  const IndexedMesh m = float_mesh(1000, 1500, 7);
  const std::pair<const char*, Writer> writers[] = {{"binary", &write_ply}, {"ascii", &write_ply_ascii}};
  for (const auto& [name, writer] : writers) {
    INFO(name);
    gftest::TempDir tmp;
    std::string path = tmp.file("float.ply");
    writer(path, m, {});
    PlyData d = read_ply(path);
    CHECK(d.header.format == (std::string(name) == "ascii" ? PlyFormat::ascii : PlyFormat::binary_little_endian));
    check_same_mesh(m, d.mesh);
    CHECK(d.stats.has_colors);
    CHECK(tmp.entries() == std::vector<std::string>{"float.ply"});  // no temp file left behind
  }
}

TEST_CASE("writer: double coordinates stay double", "[ply][writer]") {
  const IndexedMesh m = double_mesh();
  const std::pair<const char*, Writer> writers[] = {{"binary", &write_ply}, {"ascii", &write_ply_ascii}};
  for (const auto& [name, writer] : writers) {
    INFO(name);
    gftest::TempDir tmp;
    std::string path = tmp.file("double.ply");
    writer(path, m, {});
    gravifix::PlyHeader h = gravifix::read_ply_header(path);
    REQUIRE(h.element("vertex") != nullptr);
    const gravifix::PlyElement& v = *h.element("vertex");
    REQUIRE(v.find("x") >= 0);
    CHECK(v.properties[v.find("x")].type == PlyScalar::float64);
    PlyData d = read_ply(path);
    check_same_mesh(m, d.mesh);
    CHECK(d.mesh.colors.empty());
    CHECK_FALSE(d.stats.has_colors);
  }
}

TEST_CASE("writer: read -> write -> read keeps positions, colours, triangles, diagnosis", "[ply][writer]") {
  gftest::TempDir tmp;
  // Source files in three encodings: the tiny ascii cube, and generated binary ones with float and
  // double coordinates and float colours (which come back as the same uchar values).
  std::vector<std::string> sources = {gftest::data_file("cube_open.ply"), gftest::data_file("polygons.ply"),
                                      gftest::data_file("point_cloud.ply")};
  {
    const gftest::RefCube c = gftest::ref_cube();
    for (const char* coord : {"float", "double"}) {
      auto els = gftest::simple_mesh_elements(c.positions, {}, coord);
      for (const char* n : {"red", "green", "blue", "alpha"}) els[0].props.push_back({n, "float", ""});
      for (std::size_t i = 0; i < 8; ++i)
        for (int k = 0; k < 4; ++k) els[0].records[i].push_back({c.rgba[4 * i + k] / 255.0});
      for (std::size_t f = 0; f < 10; ++f)
        els[1].records.push_back({{double(c.triangles[3 * f]), double(c.triangles[3 * f + 1]),
                                   double(c.triangles[3 * f + 2])}});
      gftest::GenStyle s;
      s.enc = gftest::Enc::binary_be;
      std::string p = tmp.file(std::string("source_") + coord + ".ply");
      gftest::write_bytes(p, gftest::make_ply(els, s));
      sources.push_back(p);
    }
  }
  for (const std::string& src : sources) {
    INFO(src);
    PlyData a = read_ply(src);
    for (Writer writer : {&write_ply, &write_ply_ascii}) {
      std::string out = tmp.file("roundtrip.ply");
      writer(out, a.mesh, {});
      PlyData b = read_ply(out);
      check_same_mesh(a.mesh, b.mesh);
      gravifix::MeshDiagnosis da = gravifix::diagnose_mesh(a.mesh), db = gravifix::diagnose_mesh(b.mesh);
      CHECK(da.boundary_edges == db.boundary_edges);
      CHECK(da.shells == db.shells);
      CHECK(da.euler_characteristic == db.euler_characteristic);
      CHECK(da.area == Approx(db.area));  // the summation order may differ between runs
      CHECK(da.bbox_diagonal == db.bbox_diagonal);
    }
  }
}

TEST_CASE("writer: header layout", "[ply][writer]") {
  gftest::TempDir tmp;
  IndexedMesh m = float_mesh(10, 5, 3);
  WriteOptions o;
  o.comments = {"written by the writer test", "second comment"};
  std::string path = tmp.file("layout.ply");
  write_ply(path, m, o);
  gravifix::PlyHeader h = gravifix::read_ply_header(path);
  CHECK(h.format == PlyFormat::binary_little_endian);
  for (const std::string& c : o.comments) {  // the writer may add comments of its own
    INFO(c);
    CHECK(std::find(h.comments.begin(), h.comments.end(), c) != h.comments.end());
  }
  REQUIRE(h.element("vertex") != nullptr);
  REQUIRE(h.element("face") != nullptr);
  CHECK(h.element_index("vertex") < h.element_index("face"));
  const gravifix::PlyElement& v = *h.element("vertex");
  const gravifix::PlyElement& f = *h.element("face");
  CHECK(v.count == 10);
  CHECK(f.count == 5);
  for (const char* n : {"x", "y", "z"}) {
    INFO(n);
    REQUIRE(v.find(n) >= 0);
    CHECK(v.properties[v.find(n)].type == PlyScalar::float32);
  }
  for (const char* n : {"red", "green", "blue", "alpha"}) {
    INFO(n);
    REQUIRE(v.find(n) >= 0);
    CHECK(v.properties[v.find(n)].type == PlyScalar::uint8);
  }
  CHECK(v.find("quality") == -1);
  REQUIRE(f.find("vertex_indices") >= 0);
  const gravifix::PlyProperty& list = f.properties[f.find("vertex_indices")];
  CHECK(list.is_list);
  CHECK(list.count_type == PlyScalar::uint8);
  CHECK((list.type == PlyScalar::int32 || list.type == PlyScalar::uint32));
  CHECK(face_flag_property(f) == -1);
  CHECK(read_ply(path).stats.file_bytes == gftest::read_bytes(path).size());
}

TEST_CASE("writer: optional properties", "[ply][writer]") {
  gftest::TempDir tmp;
  IndexedMesh m = float_mesh(6, 4, 11);
  m.quality = {0.5f, -1.25f, 3.0e-7f, 1e20f, 0.0f, 7.0f};
  m.face_flags = {0, 1, 0, 1};
  std::vector<int32_t> orig = {10, -1, 2147483647, 0, 5, -2147483647 - 1};

  SECTION("quality round trips, face flags are declared as a uchar face property") {
    for (Writer writer : {&write_ply, &write_ply_ascii}) {
      std::string p = tmp.file("props.ply");
      writer(p, m, {});
      gravifix::PlyHeader h = gravifix::read_ply_header(p);
      REQUIRE(h.element("vertex") != nullptr);
      REQUIRE(h.element("face") != nullptr);
      CHECK(h.element("vertex")->find("quality") >= 0);
      const int fp = face_flag_property(*h.element("face"));
      REQUIRE(fp >= 0);
      CHECK(h.element("face")->properties[fp].type == PlyScalar::uint8);
      PlyData d = read_ply(p);
      check_same_mesh(m, d.mesh);
      CHECK(same_bits(d.mesh.quality, m.quality));
    }
  }
  SECTION("switched off") {
    WriteOptions o;
    o.write_colors = false;
    o.write_quality = false;
    o.write_face_flags = false;
    std::string p = tmp.file("plain.ply");
    write_ply(p, m, o);
    gravifix::PlyHeader h = gravifix::read_ply_header(p);
    const gravifix::PlyElement& v = *h.element("vertex");
    CHECK(v.find("red") == -1);
    CHECK(v.find("alpha") == -1);
    CHECK(v.find("quality") == -1);
    CHECK(face_flag_property(*h.element("face")) == -1);
    PlyData d = read_ply(p);
    CHECK(d.mesh.colors.empty());
    CHECK(d.mesh.quality.empty());
    CHECK(d.mesh.face_flags.empty());
    CHECK(same_bits(d.mesh.positions, m.positions));
    CHECK(d.mesh.triangles == m.triangles);
  }
  SECTION("extra vertex ints") {
    WriteOptions o;
    o.extra_vertex_ints = {{"orig_index", &orig}};
    std::string p = tmp.file("orig.ply");
    write_ply_ascii(p, m, o);
    gravifix::PlyHeader h = gravifix::read_ply_header(p);
    const gravifix::PlyElement& v = *h.element("vertex");
    const int col = v.find("orig_index");
    REQUIRE(col >= 0);
    CHECK(v.properties[col].type == PlyScalar::int32);
    // Read the values back from the ascii body: vertex records are one per line, no lists.
    std::string text = gftest::read_bytes(p);
    std::istringstream body(text.substr(h.body_offset));
    for (std::size_t i = 0; i < 6; ++i) {
      std::string line;
      REQUIRE(std::getline(body, line));
      std::istringstream tokens(line);
      std::string tok;
      for (int k = 0; k <= col; ++k) tokens >> tok;
      CHECK(tok == std::to_string(orig[i]));
    }
    // The binary writer accepts it too, and the mesh still reads back.
    std::string pb = tmp.file("orig_bin.ply");
    write_ply(pb, m, o);
    CHECK(gravifix::read_ply_header(pb).element("vertex")->find("orig_index") >= 0);
    check_same_mesh(m, read_ply(pb).mesh);
  }
}

TEST_CASE("writer: face flags written by write_ply are read back by read_ply", "[ply][writer]") {
  // Bit 0 marks faces made by hole filling: a cleaned mesh that is read again (to simplify it, or
  // to check it) must keep the mark, so the reader has to fill IndexedMesh::face_flags from the
  // "property uchar flags" the writer declares.
  gftest::TempDir tmp;
  IndexedMesh m = float_mesh(6, 4, 11);
  m.face_flags = {0, 1, 0, 1};
  for (Writer writer : {&write_ply, &write_ply_ascii}) {
    std::string p = tmp.file("flags.ply");
    writer(p, m, {});
    PlyData d = read_ply(p);
    check_same_mesh(m, d.mesh);
    CHECK(d.mesh.face_flags == m.face_flags);
  }
}

TEST_CASE("writer: a large mesh streams through its buffers intact", "[ply][writer]") {
  // 300k vertices / 600k faces: about 11 MB, more than any sane write buffer.
  const IndexedMesh m = float_mesh(300000, 600000, 99);
  gftest::TempDir tmp;
  std::string path = tmp.file("large.ply");
  write_ply(path, m, {});
  PlyData d = read_ply(path);
  check_same_mesh(m, d.mesh);
  CHECK(tmp.entries() == std::vector<std::string>{"large.ply"});
}

TEST_CASE("writer: empty mesh and point cloud", "[ply][writer]") {
  gftest::TempDir tmp;
  for (Writer writer : {&write_ply, &write_ply_ascii}) {
    IndexedMesh empty;
    std::string p = tmp.file("empty.ply");
    writer(p, empty, {});
    PlyData d = read_ply(p);
    CHECK(d.mesh.vertex_count() == 0);
    CHECK(d.mesh.face_count() == 0);

    IndexedMesh cloud;
    cloud.positions = {1, 2, 3, 4, 5, 6};
    cloud.colors = {1, 2, 3, 4, 5, 6, 7, 8};
    std::string pc = tmp.file("cloud.ply");
    writer(pc, cloud, {});
    PlyData c = read_ply(pc);
    check_same_mesh(cloud, c.mesh);
  }
}

TEST_CASE("writer: atomic rename", "[ply][writer][errors]") {
  const IndexedMesh m = float_mesh(20, 30, 5);
  SECTION("overwrites an existing file completely") {
    gftest::TempDir tmp;
    std::string p = tmp.file("out.ply");
    gftest::write_bytes(p, std::string(100000, 'x'));  // longer than the mesh file
    write_ply(p, m, {});
    check_same_mesh(m, read_ply(p).mesh);
    CHECK(gftest::read_bytes(p).size() < 100000);
    CHECK(tmp.entries() == std::vector<std::string>{"out.ply"});
  }
  SECTION("non-existent directory: IoError and nothing written") {
    for (Writer writer : {&write_ply, &write_ply_ascii}) {
      gftest::TempDir tmp;
      std::string p = tmp.file("missing_dir/out.ply");
      try {
        writer(p, m, {});
        FAIL_CHECK("no IoError");
      } catch (const gravifix::IoError& e) {
        CHECK_THAT(std::string(e.what()), Contains("out.ply"));
      }
      CHECK(tmp.entries().empty());
    }
  }
  SECTION("destination is a directory: IoError, temp file removed") {
    gftest::TempDir tmp;
    std::filesystem::create_directory(tmp.path() / "taken");
    CHECK_THROWS_AS(write_ply(tmp.file("taken"), m, {}), gravifix::IoError);
    CHECK(tmp.entries() == std::vector<std::string>{"taken"});
    CHECK(std::filesystem::is_empty(tmp.path() / "taken"));
  }
}

TEST_CASE("writer: the stream writer's interleaved faces and vertex blocks in any order give write_ply's bytes",
          "[ply][writer]") {
  IndexedMesh m = float_mesh(5000, 9000, 11);
  m.quality.assign(m.vertex_count(), 0.5f);
  m.face_flags.assign(m.face_count(), 0);
  for (std::size_t f = 0; f < m.face_count(); f += 7) m.face_flags[f] = 1;
  gftest::TempDir tmp;
  WriteOptions wo;
  wo.comments = {"a comment"};
  const std::vector<gravifix::RawElement> none;
  wo.extra_elements = &none;
  write_ply(tmp.file("whole.ply"), m, wo);
  gravifix::PlyLayout layout;
  layout.vertices = m.vertex_count();
  layout.faces = m.face_count();
  layout.colors = layout.quality = layout.face_flags = true;
  auto vertex = [&](std::size_t i) { return std::vector<double>(&m.positions[3 * i], &m.positions[3 * i] + 3); };
  SECTION("vertex() and face() interleaved") {
    gravifix::PlyStreamWriter w(tmp.file("stream.ply"), layout, wo);
    for (std::size_t i = 0; i < std::max(m.vertex_count(), m.face_count()); ++i) {
      if (i < m.face_count()) w.face(&m.triangles[3 * i], m.face_flags[i]);
      if (i < m.vertex_count()) w.vertex(vertex(i).data(), &m.colors[4 * i], m.quality[i]);
    }
    w.commit();
    CHECK(gftest::read_bytes(tmp.file("stream.ply")) == gftest::read_bytes(tmp.file("whole.ply")));
  }
  SECTION("vertex blocks written backwards, from two threads") {
    gravifix::PlyStreamWriter w(tmp.file("stream.ply"), layout, wo);
    for (std::size_t f = 0; f < m.face_count(); ++f) w.face(&m.triangles[3 * f], m.face_flags[f]);
    const std::size_t block = 1000, vb = w.vertex_bytes();
    CHECK(vb == 12 + 4 + 4);
    auto write_block = [&](std::size_t first) {
      const std::size_t n = std::min(block, m.vertex_count() - first);
      std::vector<char> buf(n * vb);
      for (std::size_t i = 0; i < n; ++i)
        w.encode_vertex(buf.data() + i * vb, vertex(first + i).data(), &m.colors[4 * (first + i)], m.quality[first + i]);
      w.write_vertices(first, buf.data(), n);
    };
    std::thread other([&] {
      for (std::size_t b = 0; b < m.vertex_count(); b += 2 * block) write_block(b);
    });
    for (std::size_t b = block; b < m.vertex_count(); b += 2 * block) write_block(b);
    other.join();
    w.commit();
    CHECK(gftest::read_bytes(tmp.file("stream.ply")) == gftest::read_bytes(tmp.file("whole.ply")));
  }
  SECTION("a vertex short: logic_error at commit, nothing left behind") {
    {
      gravifix::PlyStreamWriter w(tmp.file("short.ply"), layout, wo);
      for (std::size_t f = 0; f < m.face_count(); ++f) w.face(&m.triangles[3 * f], m.face_flags[f]);
      for (std::size_t i = 0; i + 1 < m.vertex_count(); ++i) w.vertex(vertex(i).data(), &m.colors[4 * i], m.quality[i]);
      CHECK_THROWS_AS(w.commit(), std::logic_error);
    }
    CHECK(tmp.entries() == std::vector<std::string>{"whole.ply"});
  }
}
