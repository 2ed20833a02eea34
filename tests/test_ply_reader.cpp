// Tests for src/stream/ply_reader: what the reader puts in the mesh and its stats for the tiny
// hand-written files, the same mesh in every encoding/type/layout variant, and every kind of bad
// input (each must be a PlyError naming the file and the line or byte position).
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "mesh/diagnose.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using gftest::Enc;
using gftest::GenElement;
using gftest::GenProp;
using gftest::GenStyle;
using gravifix::PlyData;
using gravifix::PlyError;
using gravifix::PlyFormat;
using gravifix::read_ply;
using gravifix::ReadOptions;

namespace {

/// The message of the PlyError that reading `path` throws; fails the test when nothing is thrown.
/// Any other exception type escapes, which also fails the test (e.g. std::bad_alloc).
std::string read_error(const std::string& path, const ReadOptions& options = {}) {
  try {
    read_ply(path, options);
  } catch (const PlyError& e) {
    return e.what();
  }
  FAIL_CHECK("no PlyError reading " << path);
  return "";
}

ReadOptions spill_always(const gftest::TempDir& dir) {
  ReadOptions o;
  o.ascii_spill_bytes = 0;
  o.temp_dir = dir.path().string();
  return o;
}

// ---- the variant generator ----------------------------------------------------------------------

enum class Colour { none, uchar_rgb, uchar_rgba, uint8_rgba, float_rgb, float_rgba };
const char* colour_name(Colour c) {
  switch (c) {
    case Colour::none: return "no colour";
    case Colour::uchar_rgb: return "uchar rgb";
    case Colour::uchar_rgba: return "uchar rgba";
    case Colour::uint8_rgba: return "uint8 rgba";
    case Colour::float_rgb: return "float rgb";
    case Colour::float_rgba: return "float rgba";
  }
  return "?";
}
bool has_alpha(Colour c) { return c == Colour::uchar_rgba || c == Colour::uint8_rgba || c == Colour::float_rgba; }
bool is_float(Colour c) { return c == Colour::float_rgb || c == Colour::float_rgba; }

struct Variant {
  Enc enc = Enc::ascii;
  std::string coord = "float";
  Colour colour = Colour::uchar_rgba;
  std::string count_type = "uchar";
  std::string index_type = "int";
  std::string face_prop = "vertex_indices";
  bool normals = true;
  bool extra_elements = false;      // unknown elements before vertex, between vertex and face, after face
  bool extra_vertex_props = false;  // int flags before x; confidence, quality, uchar material after
  bool extra_face_props = false;    // uchar kind before the index list; texcoord list and int after it
  bool comments = false;            // comment / obj_info lines, also between property lines
  bool crlf = false;                // CRLF in the header, and in the body when ascii
  bool padded = false;              // counts padded with spaces; ascii tokens separated by 2 spaces

  std::string label() const {
    std::string s = std::string(gftest::format_name(enc)) + ", coords " + coord + ", " + colour_name(colour) +
                    ", list " + count_type + " " + index_type + " " + face_prop;
    if (!normals) s += ", no normals";
    if (extra_elements) s += ", extra elements";
    if (extra_vertex_props) s += ", extra vertex props";
    if (extra_face_props) s += ", extra face props";
    if (comments) s += ", comments";
    if (crlf) s += ", CRLF";
    if (padded) s += ", padded";
    return s;
  }
};

double vertex_quality(std::size_t i) { return 0.25 * static_cast<double>(i) - 0.5; }  // exact in float

std::string make_variant(const Variant& v) {
  const gftest::RefCube c = gftest::ref_cube();
  std::vector<GenElement> els;
  if (v.extra_elements) {
    // Lists with int and uchar length types that the reader must step over record by record.
    GenElement material{"material",
                        {{"id", "uchar", ""},
                         {"coeffs", "float", "uchar"},
                         {"refs", "int", "int"},
                         {"weight", "double", ""}},
                        {}};
    material.records.push_back({{7}, {0.5, 0.25, 1}, {1, 2, 3, 4, 5}, {3.5}});
    material.records.push_back({{9}, {}, {42}, {-1}});
    els.push_back(material);
  }
  GenElement vert{"vertex", {}, {}};
  if (v.extra_vertex_props) vert.props.push_back({"flags", "int", ""});
  for (const char* n : {"x", "y", "z"}) vert.props.push_back({n, v.coord, ""});
  if (v.extra_vertex_props) vert.props.push_back({"confidence", "float", ""});
  if (v.normals)
    for (const char* n : {"nx", "ny", "nz"}) vert.props.push_back({n, v.coord, ""});
  const std::string ctype = is_float(v.colour) ? "float" : v.colour == Colour::uint8_rgba ? "uint8" : "uchar";
  const int channels = v.colour == Colour::none ? 0 : has_alpha(v.colour) ? 4 : 3;
  const char* channel_names[4] = {"red", "green", "blue", "alpha"};
  for (int k = 0; k < channels; ++k) vert.props.push_back({channel_names[k], ctype, ""});
  if (v.extra_vertex_props) {
    vert.props.push_back({"quality", "float", ""});
    vert.props.push_back({"material", "uchar", ""});
  }
  for (std::size_t i = 0; i < 8; ++i) {
    std::vector<std::vector<double>> rec;
    if (v.extra_vertex_props) rec.push_back({3.0 * static_cast<double>(i) - 5.0});
    for (int k = 0; k < 3; ++k) rec.push_back({c.positions[3 * i + k]});
    if (v.extra_vertex_props) rec.push_back({0.5 + static_cast<double>(i)});
    if (v.normals)
      for (int k = 0; k < 3; ++k) rec.push_back({c.normals[3 * i + k]});
    for (int k = 0; k < channels; ++k) {
      double value = c.rgba[4 * i + k];
      rec.push_back({is_float(v.colour) ? value / 255.0 : value});
    }
    if (v.extra_vertex_props) {
      rec.push_back({vertex_quality(i)});
      rec.push_back({static_cast<double>(i % 3)});
    }
    vert.records.push_back(rec);
  }
  els.push_back(vert);
  if (v.extra_elements) {
    GenElement edge{"edge", {{"vertex1", "int", ""}, {"vertex2", "int", ""}, {"tags", "uchar", "ushort"}}, {}};
    edge.records = {{{0}, {1}, {1, 2}}, {{1}, {2}, {}}, {{2}, {3}, {255, 0, 7}}};
    els.push_back(edge);
  }
  GenElement face{"face", {}, {}};
  if (v.extra_face_props) face.props.push_back({"kind", "uchar", ""});
  face.props.push_back({v.face_prop, v.index_type, v.count_type});
  if (v.extra_face_props) {
    face.props.push_back({"texcoord", "float", "uchar"});
    face.props.push_back({"material_index", "int", ""});
  }
  for (std::size_t f = 0; f < 10; ++f) {
    std::vector<std::vector<double>> rec;
    if (v.extra_face_props) rec.push_back({static_cast<double>(f % 4)});
    rec.push_back({static_cast<double>(c.triangles[3 * f]), static_cast<double>(c.triangles[3 * f + 1]),
                   static_cast<double>(c.triangles[3 * f + 2])});
    if (v.extra_face_props) {
      rec.push_back({0, 0.5, 1, 0.5, 0.25, 0.125});
      rec.push_back({static_cast<double>(f) - 3});
    }
    face.records.push_back(rec);
  }
  els.push_back(face);
  if (v.extra_elements) {
    GenElement camera{"camera",
                      {{"view_px", "float", ""}, {"view_py", "float", ""}, {"viewportx", "int", ""}, {"k", "double", "uchar"}},
                      {}};
    camera.records = {{{1.5}, {-2}, {640}, {0.1, 0.2, 0.3, 0.4}}};
    els.push_back(camera);
  }
  GenStyle style;
  style.enc = v.enc;
  style.crlf = v.crlf;
  if (v.padded) {
    style.count_pad = "       ";
    style.separator = "  ";
    style.trailing_space = true;
  }
  if (v.comments) {
    style.header_lines = {"comment VCGLIB generated", "obj_info is_mesh 1", "comment"};
    style.inner_lines = {{v.extra_elements ? 1u : 0u, "comment between properties"}};
  }
  return gftest::make_ply(els, style);
}

std::vector<Variant> all_variants() {
  const std::pair<const char*, const char*> list_types[] = {
      {"uchar", "int"},   {"uint8", "int32"}, {"ushort", "uint"}, {"uint16", "uint32"},
      {"uint", "short"},  {"uint32", "int16"}, {"uchar", "ushort"}, {"int", "uint8"}};
  const Colour colours[] = {Colour::none,       Colour::uchar_rgb, Colour::uchar_rgba,
                            Colour::uint8_rgba, Colour::float_rgb, Colour::float_rgba};
  std::vector<Variant> out;
  unsigned k = 0;
  for (Enc enc : {Enc::ascii, Enc::binary_le, Enc::binary_be})
    for (const char* coord : {"float", "float32", "double", "float64"})
      for (Colour col : colours) {
        Variant v;
        v.enc = enc;
        v.coord = coord;
        v.colour = col;
        v.count_type = list_types[k % 8].first;
        v.index_type = list_types[k % 8].second;
        v.face_prop = k % 2 ? "vertex_index" : "vertex_indices";
        v.normals = k % 7 != 3;
        v.extra_elements = k % 3 == 0;
        v.extra_vertex_props = k % 4 == 1;
        v.extra_face_props = k % 5 == 2;
        v.comments = k % 2 == 1;
        v.crlf = k % 3 == 1;
        v.padded = k % 4 == 2;
        out.push_back(v);
        ++k;
      }
  // And every feature at once, per encoding.
  for (Enc enc : {Enc::ascii, Enc::binary_le, Enc::binary_be}) {
    Variant v;
    v.enc = enc;
    v.coord = "double";
    v.colour = Colour::float_rgba;
    v.count_type = "uint";
    v.index_type = "int16";
    v.face_prop = "vertex_index";
    v.extra_elements = v.extra_vertex_props = v.extra_face_props = v.comments = v.crlf = v.padded = true;
    out.push_back(v);
  }
  return out;
}

PlyFormat to_format(Enc e) {
  return e == Enc::ascii ? PlyFormat::ascii
         : e == Enc::binary_le ? PlyFormat::binary_little_endian
                               : PlyFormat::binary_big_endian;
}

/// The diagnosis every variant of the reference cube must give (see gftest::ref_cube).
void check_ref_cube_diagnosis(const gravifix::MeshDiagnosis& d) {
  CHECK(d.vertices == 8);
  CHECK(d.faces == 10);
  CHECK(d.shells == 1);
  CHECK(d.boundary_edges == 4);  // 4-5 5-6 6-7 7-4
  CHECK(d.boundary_loops == 1);
  CHECK(d.nonmanifold_edges == 0);
  CHECK(d.nonmanifold_vertices == 0);
  CHECK(d.inconsistent_edges == 0);
  CHECK(d.degenerate_faces == 0);
  CHECK(d.repeated_index_faces == 0);
  CHECK(d.duplicate_vertices == 0);
  CHECK(d.duplicate_faces == 0);
  CHECK(d.unreferenced_vertices == 0);
  CHECK(d.invalid_vertices == 0);
  CHECK(d.euler_characteristic == 1);  // 8 - 17 + 10
  CHECK(d.area == Approx(159.84375));
  CHECK(d.bbox_diagonal == Approx(std::sqrt(3.75 * 3.75 + 2.875 * 2.875 + 11.25 * 11.25)));
}

void check_variant(const Variant& v, const PlyData& d) {
  const gftest::RefCube c = gftest::ref_cube();
  CHECK(d.header.format == to_format(v.enc));
  CHECK(d.mesh.vertex_count() == 8);
  CHECK(d.mesh.face_count() == 10);
  if (d.mesh.vertex_count() != 8 || d.mesh.face_count() != 10) return;
  CHECK(d.mesh.positions == c.positions);  // exact: every coordinate is representable in float
  CHECK(d.mesh.double_precision == (v.coord == "double" || v.coord == "float64"));
  CHECK(d.mesh.triangles == c.triangles);
  CHECK(d.stats.has_face_element);
  CHECK(d.stats.has_normals == v.normals);
  CHECK(d.stats.has_colors == (v.colour != Colour::none));
  CHECK(d.stats.polygons_triangulated == 0);
  CHECK(d.stats.faces_too_short == 0);
  CHECK(d.stats.invalid_faces == 0);
  CHECK(d.stats.nonfinite_vertices == 0);
  if (v.colour == Colour::none) {
    CHECK(d.mesh.colors.empty());
  } else {
    CHECK(d.mesh.colors.size() == 32);
    std::vector<uint8_t> expected = c.rgba;
    if (!has_alpha(v.colour))
      for (std::size_t i = 0; i < 8; ++i) expected[4 * i + 3] = 255;  // no alpha: opaque
    CHECK(d.mesh.colors == expected);
  }
  check_ref_cube_diagnosis(gravifix::diagnose_mesh(d.mesh));
}

/// A binary_little_endian tetrahedron whose extra vertices hold NaN / Inf in float or double.
std::string nonfinite_binary(const std::string& coord, Enc enc) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto els = gftest::simple_mesh_elements({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, nan, 0, 0, 0, inf, -inf},
                                          {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}, coord);
  GenStyle s;
  s.enc = enc;
  return gftest::make_ply(els, s);
}

}  // namespace

// ---- tiny hand-written files ----------------------------------------------------------------------

TEST_CASE("reader: tetrahedron positions and faces", "[ply][reader]") {
  PlyData d = read_ply(gftest::data_file("tetrahedron.ply"));
  CHECK(d.header.format == PlyFormat::ascii);
  CHECK(d.mesh.positions == std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
  CHECK(d.mesh.colors.empty());
  CHECK(d.mesh.quality.empty());
  CHECK_FALSE(d.mesh.double_precision);
  CHECK(d.stats.has_face_element);
  CHECK_FALSE(d.stats.has_colors);
  CHECK_FALSE(d.stats.has_normals);
  CHECK_FALSE(d.stats.spilled);  // tiny ascii file, default threshold 256 MiB
  CHECK(d.stats.file_bytes == gftest::read_bytes(gftest::data_file("tetrahedron.ply")).size());
}

TEST_CASE("reader: point cloud without a face element", "[ply][reader]") {
  PlyData d = read_ply(gftest::data_file("point_cloud.ply"));
  CHECK_FALSE(d.stats.has_face_element);
  CHECK(d.mesh.vertex_count() == 5);
  CHECK(d.mesh.face_count() == 0);
  CHECK(d.stats.has_colors);
  // rgb without alpha: alpha is opaque 255.
  CHECK(d.mesh.colors == std::vector<uint8_t>{255, 0,  0,  255, 0,   255, 0,   255, 0,   0,
                                              255, 255, 10, 20, 30,  255, 255, 255, 255, 255});
}

TEST_CASE("reader: element face 0", "[ply][reader]") {
  PlyData d = read_ply(gftest::data_file("face_zero.ply"));
  CHECK(d.stats.has_face_element);
  CHECK(d.mesh.vertex_count() == 5);
  CHECK(d.mesh.face_count() == 0);
  CHECK(d.mesh.triangles.empty());
}

TEST_CASE("reader: polygons are fan-triangulated", "[ply][reader]") {
  // 1 triangle + quad (2 triangles) + pentagon (3 triangles) = 6 faces; 2 polygons triangulated.
  PlyData d = read_ply(gftest::data_file("polygons.ply"));
  CHECK(d.stats.polygons_triangulated == 2);
  CHECK(d.stats.faces_too_short == 0);
  REQUIRE(d.mesh.face_count() == 6);
  CHECK(d.mesh.triangles ==
        std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 3, 5, 6, 7, 8, 9, 7, 9, 10, 7, 10, 11});
}

TEST_CASE("reader: faces with fewer than 3 corners are dropped and counted", "[ply][reader]") {
  // A triangle, a 2-corner face and a 0-corner face.
  PlyData d = read_ply(gftest::data_file("short_faces.ply"));
  CHECK(d.stats.faces_too_short == 2);
  CHECK(d.stats.polygons_triangulated == 0);
  CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 1, 2});
}

TEST_CASE("reader: out-of-range and negative indices", "[ply][reader]") {
  const std::string path = gftest::data_file("bad_indices.ply");
  SECTION("default options: counted and dropped") {
    PlyData d = read_ply(path);
    CHECK(d.stats.invalid_faces == 2);  // "3 0 1 7" (7 >= 4) and "3 0 -1 3"
    CHECK(d.mesh.vertex_count() == 4);
    CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 2, 1, 1, 2, 3});
  }
  SECTION("strict: a PlyError at the first bad face, line 16") {
    ReadOptions o;
    o.strict_indices = true;
    CHECK_THAT(read_error(path, o), Contains("bad_indices.ply") && Contains("line 16"));
  }
  SECTION("strict: a negative index, line 14") {
    gftest::TempDir tmp;
    std::string p = tmp.file("negative_index.ply");
    gftest::write_bytes(p,
                        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 0 0\n0 1 0\n"  // lines 10-12
                        "3 0 1 2\n"              // line 13
                        "3 0 -1 2\n");           // line 14
    ReadOptions o;
    o.strict_indices = true;
    CHECK_THAT(read_error(p, o), Contains("negative_index.ply") && Contains("line 14"));
    CHECK(read_ply(p).stats.invalid_faces == 1);
  }
  SECTION("binary, uint indices: 4294967295 is out of range") {
    gftest::TempDir tmp;
    std::string p = tmp.file("bad_indices_bin.ply");
    auto els = gftest::simple_mesh_elements({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1},
                                            {{0, 2, 1}, {0, 1, 4294967295.0}, {0, 4, 3}, {1, 2, 3}}, "float",
                                            "uchar", "uint");
    GenStyle s;
    s.enc = Enc::binary_le;
    gftest::write_bytes(p, gftest::make_ply(els, s));
    PlyData d = read_ply(p);
    CHECK(d.stats.invalid_faces == 2);
    CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 2, 1, 1, 2, 3});
    ReadOptions o;
    o.strict_indices = true;
    CHECK_THAT(read_error(p, o), Contains("bad_indices_bin.ply") && Contains("byte"));
  }
}

TEST_CASE("reader: NaN and Inf coordinates are kept and counted", "[ply][reader]") {
  SECTION("ascii") {
    PlyData d = read_ply(gftest::data_file("nonfinite.ply"));
    CHECK(d.stats.nonfinite_vertices == 2);
    REQUIRE(d.mesh.vertex_count() == 6);
    CHECK(std::isnan(d.mesh.positions[12]));
    CHECK(d.mesh.positions[16] == std::numeric_limits<double>::infinity());
    CHECK(d.mesh.positions[17] == -std::numeric_limits<double>::infinity());
    CHECK(d.mesh.face_count() == 4);
  }
  for (const char* coord : {"float", "double"})
    for (Enc enc : {Enc::binary_le, Enc::binary_be}) {
      DYNAMIC_SECTION("binary " << coord << " " << gftest::format_name(enc)) {
        gftest::TempDir tmp;
        std::string p = tmp.file("nonfinite.ply");
        gftest::write_bytes(p, nonfinite_binary(coord, enc));
        PlyData d = read_ply(p);
        CHECK(d.stats.nonfinite_vertices == 2);
        REQUIRE(d.mesh.vertex_count() == 6);
        CHECK(std::isnan(d.mesh.positions[12]));
        CHECK(d.mesh.positions[16] == std::numeric_limits<double>::infinity());
        CHECK(d.mesh.positions[17] == -std::numeric_limits<double>::infinity());
        CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
      }
    }
}

// ---- one mesh, every encoding and layout -----------------------------------------------------------

TEST_CASE("reader: every encoding, type and layout variant gives the same mesh", "[ply][reader][variants]") {
  gftest::TempDir tmp;
  gftest::TempDir spill;
  const std::vector<Variant> variants = all_variants();
  REQUIRE(variants.size() == 75);
  int n = 0;
  for (const Variant& v : variants) {
    INFO("variant " << n << ": " << v.label());
    std::string path = tmp.file("variant" + std::to_string(n++) + ".ply");
    gftest::write_bytes(path, make_variant(v));
    check_variant(v, read_ply(path));
    if (v.enc == Enc::ascii) {
      // The same file through the ascii -> binary spill path.
      PlyData s = read_ply(path, spill_always(spill));
      CHECK(s.stats.spilled);
      check_variant(v, s);
    }
  }
  // Spill files are removed once the mesh is read.
  CHECK(spill.entries().empty());
}

TEST_CASE("reader: comments and obj_info of a variant are kept verbatim", "[ply][reader]") {
  Variant v;
  v.comments = true;
  v.crlf = true;
  gftest::TempDir tmp;
  std::string path = tmp.file("comments.ply");
  gftest::write_bytes(path, make_variant(v));
  PlyData d = read_ply(path);
  REQUIRE(d.header.comments.size() == 4);
  CHECK(d.header.comments[0] == "VCGLIB generated");
  CHECK(d.header.comments[1] == "is_mesh 1");
  CHECK(d.header.comments[2].empty());  // a bare "comment" line
  CHECK(d.header.comments[3] == "between properties");
}

TEST_CASE("reader: a vertex quality property fills IndexedMesh::quality", "[ply][reader]") {
  for (Enc enc : {Enc::ascii, Enc::binary_le, Enc::binary_be}) {
    INFO(gftest::format_name(enc));
    Variant v;
    v.enc = enc;
    v.extra_vertex_props = true;
    gftest::TempDir tmp;
    std::string path = tmp.file("quality.ply");
    gftest::write_bytes(path, make_variant(v));
    PlyData d = read_ply(path);
    std::vector<float> expected;
    for (std::size_t i = 0; i < 8; ++i) expected.push_back(static_cast<float>(vertex_quality(i)));
    CHECK(d.mesh.quality == expected);
  }
}

TEST_CASE("reader: float colours are scaled by 255 and rounded", "[ply][reader]") {
  // 1.0 -> 255, 0.5 -> 127.5 -> 128, 0.2 -> 51, 0.998 -> 254.49 -> 254, 0.0 -> 0.
  GenElement v{"vertex",
               {{"x", "float", ""}, {"y", "float", ""}, {"z", "float", ""},
                {"red", "float", ""}, {"green", "float", ""}, {"blue", "float", ""}},
               {}};
  v.records = {{{0}, {0}, {0}, {1.0}, {0.5}, {0.2}}, {{1}, {0}, {0}, {0.998}, {0.0}, {1.0}}};
  for (Enc enc : {Enc::ascii, Enc::binary_le}) {
    INFO(gftest::format_name(enc));
    GenStyle s;
    s.enc = enc;
    gftest::TempDir tmp;
    std::string path = tmp.file("float_colours.ply");
    gftest::write_bytes(path, gftest::make_ply({v}, s));
    PlyData d = read_ply(path);
    CHECK(d.mesh.colors == std::vector<uint8_t>{255, 128, 51, 255, 254, 0, 255, 255});
  }
}

TEST_CASE("convert_ascii_to_binary keeps elements and values", "[ply][reader]") {
  gftest::TempDir tmp;
  Variant v;
  v.extra_elements = v.extra_vertex_props = v.extra_face_props = true;
  v.coord = "double";
  std::string ascii = tmp.file("in.ply");
  std::string binary = tmp.file("out.ply");
  gftest::write_bytes(ascii, make_variant(v));
  gravifix::convert_ascii_to_binary(ascii, binary);
  gravifix::PlyHeader a = gravifix::read_ply_header(ascii);
  gravifix::PlyHeader b = gravifix::read_ply_header(binary);
  CHECK(b.format == PlyFormat::binary_little_endian);
  REQUIRE(a.elements.size() == b.elements.size());
  for (std::size_t e = 0; e < a.elements.size(); ++e) {
    INFO("element " << a.elements[e].name);
    CHECK(a.elements[e].name == b.elements[e].name);
    CHECK(a.elements[e].count == b.elements[e].count);
    REQUIRE(a.elements[e].properties.size() == b.elements[e].properties.size());
    for (std::size_t p = 0; p < a.elements[e].properties.size(); ++p) {
      CHECK(a.elements[e].properties[p].name == b.elements[e].properties[p].name);
      CHECK(a.elements[e].properties[p].type == b.elements[e].properties[p].type);
      CHECK(a.elements[e].properties[p].is_list == b.elements[e].properties[p].is_list);
    }
  }
  Variant vb = v;
  vb.enc = Enc::binary_le;
  check_variant(vb, read_ply(binary));

  std::string garbage = tmp.file("garbage.ply");
  gftest::write_bytes(garbage, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\nabc\n");
  CHECK_THROWS_AS(gravifix::convert_ascii_to_binary(garbage, tmp.file("garbage_out.ply")), PlyError);
}

// ---- bad input ------------------------------------------------------------------------------------

TEST_CASE("bad input: a missing file is an IoError naming it", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  std::string path = tmp.file("does_not_exist.ply");
  try {
    read_ply(path);
    FAIL("no exception");
  } catch (const gravifix::IoError& e) {
    CHECK_THAT(std::string(e.what()), Contains("does_not_exist.ply"));
  }
  CHECK_THROWS_AS(gravifix::read_ply_header(path), gravifix::IoError);
}

TEST_CASE("bad input: header problems", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  auto error_for = [&](const std::string& name, const std::string& bytes) {
    std::string p = tmp.file(name);
    gftest::write_bytes(p, bytes);
    return read_error(p);
  };
  SECTION("empty file") {
    CHECK_THAT(error_for("empty.ply", ""), Contains("empty.ply") && (Contains("line") || Contains("byte")));
  }
  SECTION("not a PLY") {
    CHECK_THAT(error_for("not_a_ply.ply", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
               Contains("not_a_ply.ply") && Contains("line 1"));
  }
  SECTION("binary junk") {
    CHECK_THAT(error_for("junk.ply", std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16)),
               Contains("junk.ply") && Contains("line 1"));
  }
  SECTION("truncated header") {
    CHECK_THAT(error_for("truncated_header.ply",
                         "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nprop"),
               Contains("truncated_header.ply") && (Contains("line") || Contains("byte")));
  }
  SECTION("unknown format") {
    CHECK_THAT(error_for("unknown_format.ply", "ply\nformat binary 1.0\nelement vertex 0\nend_header\n"),
               Contains("unknown_format.ply") && Contains("line 2"));
  }
  SECTION("unknown scalar type") {
    CHECK_THAT(error_for("unknown_type.ply",
                         "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n0\n"),
               Contains("unknown_type.ply") && Contains("line 4"));
  }
  SECTION("property before element") {
    CHECK_THAT(error_for("property_first.ply",
                         "ply\nformat ascii 1.0\ncomment x\nproperty float x\nelement vertex 1\nend_header\n0\n"),
               Contains("property_first.ply") && Contains("line 4"));
  }
}

TEST_CASE("bad input: binary body shorter than declared", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  for (Enc enc : {Enc::binary_le, Enc::binary_be}) {
    Variant v;
    v.enc = enc;
    v.extra_elements = true;  // a camera element after the faces: its record is 4+4+4+1+32 = 45 bytes
    const std::string full = make_variant(v);
    // Body: material 64 bytes, vertices 8 x 28, edges 35, faces 10 x 13, camera 45 = 498 bytes.
    // Cut inside the camera record (1, 44), inside the last face (46), inside the vertex block
    // (300) and inside the first material record (490).
    const std::size_t cuts[] = {1, 44, 46, 300, 490};
    for (std::size_t cut : cuts) {
      INFO(gftest::format_name(enc) << ", " << cut << " bytes cut");
      std::string p = tmp.file("short_body.ply");
      gftest::write_bytes(p, full.substr(0, full.size() - cut));
      CHECK_THAT(read_error(p), Contains("short_body.ply") && Contains("byte"));
    }
  }
  SECTION("header only, no body at all") {
    std::string p = tmp.file("no_body.ply");
    gftest::write_bytes(p,
                        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                        "property float y\nproperty float z\nend_header\n");
    CHECK_THAT(read_error(p), Contains("no_body.ply") && Contains("byte"));
  }
}

TEST_CASE("bad input: ascii garbage names the line", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  gftest::TempDir spill;
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";  // 9 lines
  struct Case {
    const char* name;
    std::string body;
    const char* line;
  };
  const Case cases[] = {
      {"garbage_word.ply", "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n", "line 11"},
      {"garbage_number.ply", "0 0 0\n1 0 0\n0 1.5.3 0\n3 0 1 2\n", "line 12"},
      {"garbage_index.ply", "0 0 0\n1 0 0\n0 1 0\n3 0 1 two\n", "line 13"},
      {"garbage_count.ply", "0 0 0\n1 0 0\n0 1 0\nthree 0 1 2\n", "line 13"},
      {"negative_uchar.ply", "0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n", "line 13"},
      {"uchar_overflow.ply", "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n", "line 13"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    std::string p = tmp.file(c.name);
    gftest::write_bytes(p, head + c.body);
    CHECK_THAT(read_error(p), Contains(c.name) && Contains(c.line));
    CHECK_THAT(read_error(p, spill_always(spill)), Contains(c.name) && Contains(c.line));
  }
  SECTION("CRLF: same line numbers") {
    std::string crlf;
    for (char ch : head + "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n") {
      if (ch == '\n') crlf += '\r';
      crlf += ch;
    }
    std::string p = tmp.file("garbage_crlf.ply");
    gftest::write_bytes(p, crlf);
    CHECK_THAT(read_error(p), Contains("garbage_crlf.ply") && Contains("line 11"));
  }
}

TEST_CASE("bad input: ascii body with too few tokens", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  gftest::TempDir spill;
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (const char* body : {"0 0 0\n1 0 0\n", "0 0 0\n1 0 0\n0 1 0\n", "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
                           "0 0 0\n1 0 0\n0 1"}) {
    INFO(body);
    std::string p = tmp.file("too_few.ply");
    gftest::write_bytes(p, head + body);
    CHECK_THAT(read_error(p), Contains("too_few.ply") && Contains("line"));
    CHECK_THAT(read_error(p, spill_always(spill)), Contains("too_few.ply") && Contains("line"));
  }
}

TEST_CASE("bad input: ascii body with more values than the header declares", "[ply][reader][errors]") {
  // Tokens are read without regard to lines, so a header that declares fewer properties than the
  // lines hold would shift every later value. Data left over after the last element gives it away.
  gftest::TempDir tmp;
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  SECTION("a 4th value on every vertex line") {
    std::string p = tmp.file("undeclared_property.ply");
    gftest::write_bytes(p, head + "0 0 0 0.5\n1 0 0 0.5\n0 1 0 0.5\n3 0 1 2\n");
    CHECK_THAT(read_error(p), Contains("undeclared_property.ply") && Contains("line"));
  }
  SECTION("values after the last element") {
    std::string p = tmp.file("trailing_values.ply");
    gftest::write_bytes(p, head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n");  // line 14
    CHECK_THAT(read_error(p), Contains("trailing_values.ply") && Contains("line 14"));
  }
  SECTION("trailing white space and blank lines are fine") {
    std::string p = tmp.file("trailing_space.ply");
    gftest::write_bytes(p, head + "0 0 0 \n1 0 0\n0 1 0\n3 0 1 2 \n\n  \n");
    CHECK(read_ply(p).mesh.face_count() == 1);
  }
}

TEST_CASE("bad input: absurd element counts are refused before allocating", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  struct Case {
    const char* name;
    std::string header;
    bool binary;
  };
  const Case cases[] = {
      {"huge_vertex_bin.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
       true},
      {"huge_vertex_ascii.ply",
       "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
       false},
      {"huge_vertex_2e64.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\nproperty double x\n"
       "property double y\nproperty double z\nend_header\n",
       true},
      {"huge_face_bin.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n",
       true},
      {"huge_face_ascii.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n",
       false},
      {"huge_unknown_bin.ply",
       "ply\nformat binary_little_endian 1.0\nelement range_grid 4000000000\nproperty list uchar int "
       "vertex_indices\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
       true},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    std::string bytes = c.header;
    if (c.binary) {
      bytes += std::string(1024 - bytes.size(), '\0');  // a 1 KB file
    } else {
      while (bytes.size() < 1024) bytes += "0 0 0\n";
    }
    std::string p = tmp.file(c.name);
    gftest::write_bytes(p, bytes);
    const double t0 = gftest::cpu_seconds();
    REQUIRE_THROWS_AS(read_ply(p), PlyError);
    CHECK(gftest::cpu_seconds() - t0 < 0.25 * gftest::kBuildSlowdown);  // refused up front, not after allocating gigabytes or parsing
    CHECK_THAT(read_error(p), Contains(c.name));
  }
}

TEST_CASE("bad input: negative or absurd list counts", "[ply][reader][errors]") {
  gftest::TempDir tmp;
  const std::string vertices3 = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  auto binary_file = [&](const std::string& face_decl, const std::string& face_bytes) {
    std::string s = "ply\nformat binary_little_endian 1.0\n" + vertices3 + "element face 1\n" + face_decl +
                    "\nend_header\n";
    for (int i = 0; i < 9; ++i) gftest::put_binary(s, "float", i % 2, false);
    return s + face_bytes;
  };
  std::string idx;  // three int indices 0 1 2
  for (int i = 0; i < 3; ++i) gftest::put_binary(idx, "int", i, false);

  SECTION("binary: char count -1") {
    std::string p = tmp.file("neg_count.ply");
    gftest::write_bytes(p, binary_file("property list char int vertex_indices", "\xff" + idx));
    CHECK_THAT(read_error(p), Contains("neg_count.ply") && Contains("byte"));
  }
  SECTION("binary: int count -3") {
    std::string cnt;
    gftest::put_binary(cnt, "int", -3, false);
    std::string p = tmp.file("neg_int_count.ply");
    gftest::write_bytes(p, binary_file("property list int int vertex_indices", cnt + idx));
    CHECK_THAT(read_error(p), Contains("neg_int_count.ply") && Contains("byte"));
  }
  SECTION("binary: uint count 4294967280") {
    std::string cnt;
    gftest::put_binary(cnt, "uint", 4294967280.0, false);
    std::string p = tmp.file("absurd_count.ply");
    gftest::write_bytes(p, binary_file("property list uint int vertex_indices", cnt + idx));
    const double t0 = gftest::cpu_seconds();
    CHECK_THAT(read_error(p), Contains("absurd_count.ply") && Contains("byte"));
    CHECK(gftest::cpu_seconds() - t0 < 0.25 * gftest::kBuildSlowdown);
  }
  SECTION("binary: absurd count in an unknown element that is skipped") {
    std::string s = "ply\nformat binary_little_endian 1.0\nelement range_grid 2\nproperty list uint int "
                    "vertex_indices\n" + vertices3 + "end_header\n";
    gftest::put_binary(s, "uint", 0, false);
    gftest::put_binary(s, "uint", 2000000000, false);
    for (int i = 0; i < 9; ++i) gftest::put_binary(s, "float", i, false);
    std::string p = tmp.file("absurd_skip.ply");
    gftest::write_bytes(p, s);
    CHECK_THAT(read_error(p), Contains("absurd_skip.ply") && Contains("byte"));
  }
  SECTION("ascii: char count -1") {
    std::string p = tmp.file("neg_count_ascii.ply");
    gftest::write_bytes(p, "ply\nformat ascii 1.0\n" + vertices3 +
                               "element face 1\nproperty list char int vertex_indices\nend_header\n"
                               "0 0 0\n1 0 0\n0 1 0\n-1 0 1 2\n");  // line 13
    CHECK_THAT(read_error(p), Contains("neg_count_ascii.ply") && Contains("line 13"));
  }
  SECTION("ascii: uint count 4000000000") {
    std::string p = tmp.file("absurd_count_ascii.ply");
    gftest::write_bytes(p, "ply\nformat ascii 1.0\n" + vertices3 +
                               "element face 1\nproperty list uint int vertex_indices\nend_header\n"
                               "0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");  // line 13
    const double t0 = gftest::cpu_seconds();
    CHECK_THAT(read_error(p), Contains("absurd_count_ascii.ply") && Contains("line"));
    CHECK(gftest::cpu_seconds() - t0 < 0.25 * gftest::kBuildSlowdown);
  }
}

TEST_CASE("reader: a face element declared before the vertex element", "[ply]") {
  gftest::TempDir dir;
  const std::string path = dir.file("face_first.ply");
  gftest::write_bytes(path,
                      "ply\nformat ascii 1.0\nelement face 2\nproperty list uchar int vertex_indices\n"
                      "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
                      "3 0 1 2\n3 0 2 7\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n");
  const auto d = gravifix::read_ply(path);
  CHECK(d.mesh.vertex_count() == 4);
  CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 1, 2});
  CHECK(d.stats.invalid_faces == 1);  // index 7 is checked against the declared 4 vertices
}
