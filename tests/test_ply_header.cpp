// Tests for src/stream/ply_header: scalar names, the header model and the header parser's errors.
#include <catch2/catch.hpp>
#include <string>

#include "core/errors.hpp"
#include "stream/ply_header.hpp"
#include "stream/ply_reader.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using gravifix::parse_ply_header;
using gravifix::PlyError;
using gravifix::PlyFormat;
using gravifix::PlyHeader;
using gravifix::PlyScalar;

namespace {

PlyHeader parse(const std::string& text, const std::string& file = "mem.ply") {
  return parse_ply_header(text.data(), text.size(), file);
}

/// The message of the PlyError that parsing `text` throws ("" when it does not throw).
std::string header_error(const std::string& text, const std::string& file = "mem.ply") {
  try {
    parse(text, file);
  } catch (const PlyError& e) {
    CHECK(e.file() == file);
    return e.what();
  }
  FAIL_CHECK("no PlyError for header:\n" << text);
  return "";
}

}  // namespace

TEST_CASE("parse_scalar accepts classic and sized names", "[ply][header]") {
  struct Row {
    const char* classic;
    const char* sized;
    PlyScalar type;
    std::size_t size;
  };
  const Row rows[] = {{"char", "int8", PlyScalar::int8, 1},       {"uchar", "uint8", PlyScalar::uint8, 1},
                      {"short", "int16", PlyScalar::int16, 2},    {"ushort", "uint16", PlyScalar::uint16, 2},
                      {"int", "int32", PlyScalar::int32, 4},      {"uint", "uint32", PlyScalar::uint32, 4},
                      {"float", "float32", PlyScalar::float32, 4}, {"double", "float64", PlyScalar::float64, 8}};
  for (const Row& r : rows) {
    INFO(r.classic << " / " << r.sized);
    REQUIRE(gravifix::parse_scalar(r.classic).has_value());
    REQUIRE(gravifix::parse_scalar(r.sized).has_value());
    CHECK(*gravifix::parse_scalar(r.classic) == r.type);
    CHECK(*gravifix::parse_scalar(r.sized) == r.type);
    CHECK(gravifix::scalar_size(r.type) == r.size);
    // to_string gives some valid name of the type: it must parse back to the same type.
    std::string name(gravifix::to_string(r.type));
    CHECK_FALSE(name.empty());
    CHECK(gravifix::parse_scalar(name) == r.type);
  }
  for (const char* bad : {"", "float16", "int64", "uint64", "Float", "long", "list", "float "}) {
    INFO("'" << bad << "'");
    CHECK_FALSE(gravifix::parse_scalar(bad).has_value());
  }
}

TEST_CASE("PlyFormat names are the PLY keywords", "[ply][header]") {
  CHECK(gravifix::to_string(PlyFormat::ascii) == "ascii");
  CHECK(gravifix::to_string(PlyFormat::binary_little_endian) == "binary_little_endian");
  CHECK(gravifix::to_string(PlyFormat::binary_big_endian) == "binary_big_endian");
}

TEST_CASE("header model: elements, properties, record sizes, offsets", "[ply][header]") {
  const std::string header =
      "ply\n"                                        // 1
      "format binary_big_endian 1.0\n"               // 2
      "comment VCGLIB generated\n"                   // 3
      "obj_info is_mesh 1\n"                         // 4
      "element vertex 8\n"                           // 5
      "property double x\n"                          // 6
      "property float32 y\n"                         // 7
      "property float z\n"                           // 8
      "property uchar red\n"                         // 9
      "property uint8 green\n"                       // 10
      "property uchar blue\n"                        // 11
      "property uchar alpha\n"                       // 12
      "comment this comment mentions end_header\n"   // 13: not the end
      "element face 10\n"                            // 14
      "property list uint8 int32 vertex_indices\n"   // 15
      "property int flags\n"                         // 16
      "element camera 1\n"                           // 17
      "property float focal\n"                       // 18
      "end_header\n";                                // 19
  // Binary garbage (including a NUL and a fake end_header line) follows the header.
  std::string data = header + std::string("\0\x01\x02\nend_header\n\xff", 17);
  PlyHeader h = parse(data);

  CHECK(h.format == PlyFormat::binary_big_endian);
  CHECK(h.body_offset == header.size());
  CHECK(h.header_lines == 19);
  REQUIRE(h.comments.size() == 3);
  CHECK(h.comments[0] == "VCGLIB generated");
  CHECK(h.comments[1] == "is_mesh 1");
  CHECK(h.comments[2] == "this comment mentions end_header");

  REQUIRE(h.elements.size() == 3);
  const gravifix::PlyElement& v = h.elements[0];
  CHECK(v.name == "vertex");
  CHECK(v.count == 8);
  REQUIRE(v.properties.size() == 7);
  CHECK(v.properties[0].name == "x");
  CHECK(v.properties[0].type == PlyScalar::float64);
  CHECK(v.properties[1].type == PlyScalar::float32);
  CHECK(v.properties[2].type == PlyScalar::float32);
  CHECK(v.properties[4].name == "green");
  CHECK(v.properties[4].type == PlyScalar::uint8);
  CHECK_FALSE(v.properties[0].is_list);
  CHECK(v.fixed_record_size() == 8 + 4 + 4 + 4 * 1);  // 20
  CHECK(v.find("x") == 0);
  CHECK(v.find("alpha") == 6);
  CHECK(v.find("nx") == -1);

  const gravifix::PlyElement& f = h.elements[1];
  CHECK(f.name == "face");
  CHECK(f.count == 10);
  REQUIRE(f.properties.size() == 2);
  CHECK(f.properties[0].is_list);
  CHECK(f.properties[0].count_type == PlyScalar::uint8);
  CHECK(f.properties[0].type == PlyScalar::int32);
  CHECK(f.properties[0].name == "vertex_indices");
  CHECK(f.fixed_record_size() == 0);  // has a list
  CHECK(f.find("flags") == 1);

  CHECK(h.elements[2].fixed_record_size() == 4);
  REQUIRE(h.element("camera") != nullptr);
  CHECK(h.element("camera")->count == 1);
  CHECK(h.element("edge") == nullptr);
  CHECK(h.element_index("vertex") == 0);
  CHECK(h.element_index("face") == 1);
  CHECK(h.element_index("camera") == 2);
  CHECK(h.element_index("range_grid") == -1);
}

TEST_CASE("header with CRLF line ends and padded counts", "[ply][header]") {
  const std::string header =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment made on windows\r\n"
      "element vertex       6789\r\n"
      "property float x\r\n"
      "property float y\r\n"
      "property float z\r\n"
      "element face      13574\r\n"
      "property list uchar int vertex_index\r\n"
      "end_header\r\n";
  PlyHeader h = parse(header + "0 0 0\r\n");
  CHECK(h.format == PlyFormat::ascii);
  CHECK(h.body_offset == header.size());
  CHECK(h.header_lines == 10);
  REQUIRE(h.comments.size() == 1);
  CHECK(h.comments[0] == "made on windows");  // no trailing CR
  REQUIRE(h.elements.size() == 2);
  CHECK(h.elements[0].count == 6789);
  CHECK(h.elements[1].count == 13574);
  CHECK(h.elements[0].find("z") == 2);  // "z", not "z\r"
  CHECK(h.elements[1].find("vertex_index") == 0);
  CHECK(h.elements[0].fixed_record_size() == 12);
}

TEST_CASE("header counts are 64-bit", "[ply][header]") {
  // The header parser only parses; refusing counts that cannot fit the file is the reader's job.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4294967296\nproperty float x\nend_header\n";
  PlyHeader h = parse(header);
  REQUIRE(h.elements.size() == 1);
  CHECK(h.elements[0].count == 4294967296ull);
}

TEST_CASE("elements with a zero count", "[ply][header]") {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 0\nproperty list uchar int vertex_indices\nend_header\n";
  PlyHeader h = parse(header);
  REQUIRE(h.elements.size() == 2);
  CHECK(h.elements[0].count == 0);
  CHECK(h.elements[1].count == 0);
  CHECK(h.body_offset == header.size());
}

TEST_CASE("header errors name the file and the line", "[ply][header][errors]") {
  SECTION("first line is not ply") {
    std::string msg = header_error("solid cube\nfacet normal 0 0 1\n", "cube.stl");
    CHECK_THAT(msg, Contains("cube.stl") && Contains("line 1"));
  }
  SECTION("first line is plyx") {
    std::string msg = header_error("plyx\nformat ascii 1.0\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 1"));
  }
  SECTION("empty data") {
    std::string msg = header_error("");
    CHECK_THAT(msg, Contains("mem.ply") && (Contains("line") || Contains("byte")));
  }
  SECTION("no end_header") {
    std::string msg = header_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
    CHECK_THAT(msg, Contains("mem.ply") && (Contains("line") || Contains("byte")));
  }
  SECTION("no end_header, data stops mid-line") {
    std::string msg = header_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty flo");
    CHECK_THAT(msg, Contains("mem.ply") && (Contains("line") || Contains("byte")));
  }
  SECTION("unknown format") {
    std::string msg = header_error("ply\nformat binary_middle_endian 1.0\nelement vertex 1\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 2"));
  }
  SECTION("no format line") {
    std::string msg = header_error("ply\nelement vertex 1\nproperty float x\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line"));
  }
  SECTION("unknown scalar type") {
    std::string msg = header_error(
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float128 y\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 5"));
  }
  SECTION("unknown list item type") {
    std::string msg = header_error(
        "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar integer vertex_indices\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 4"));
  }
  SECTION("property before element") {
    std::string msg =
        header_error("ply\nformat ascii 1.0\nproperty float x\nelement vertex 1\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 3"));
  }
  SECTION("count is not a number") {
    std::string msg =
        header_error("ply\nformat ascii 1.0\nelement vertex eight\nproperty float x\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 3"));
  }
  SECTION("count is negative") {
    std::string msg = header_error("ply\nformat ascii 1.0\nelement vertex -8\nproperty float x\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 3"));
  }
  SECTION("count overflows 64 bits") {
    std::string msg = header_error(
        "ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nproperty float x\nend_header\n");
    CHECK_THAT(msg, Contains("mem.ply") && Contains("line 3"));
  }
}

TEST_CASE("read_ply_header reads a file's header only", "[ply][header]") {
  gravifix::PlyHeader h = gravifix::read_ply_header(gftest::data_file("cube_open.ply"));
  CHECK(h.format == PlyFormat::ascii);
  REQUIRE(h.element("vertex") != nullptr);
  REQUIRE(h.element("face") != nullptr);
  CHECK(h.element("vertex")->count == 8);
  CHECK(h.element("face")->count == 10);
  CHECK(h.header_lines == 10);
  REQUIRE(h.comments.size() == 1);

  // The body is not read: a header followed by a truncated body is still a valid header.
  gftest::TempDir tmp;
  std::string path = tmp.file("header_only.ply");
  gftest::write_bytes(path, "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n"
                            "property float y\nproperty float z\nend_header\n\x01\x02");
  gravifix::PlyHeader h2 = gravifix::read_ply_header(path);
  CHECK(h2.elements.at(0).count == 1000);

  CHECK_THROWS_AS(gravifix::read_ply_header(tmp.file("missing.ply")), gravifix::IoError);
}
