// MappedPly, the out-of-core pipeline's reader: positions and face streams for every record layout,
// including the direct paths (packed native xyz; `list uchar int|uint` triangles) and the records
// they hand to the general one.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "stream/mapped_ply.hpp"
#include "test_util.hpp"

namespace {

struct Layout {
  std::string name;
  bool big_endian = false;
  bool double_xyz = false;
  bool xyz_apart = false;             // a property between y and z: not packed
  std::string count_type = "uchar";   // of the index list
  std::string index_type = "int";
  bool extra_before = false, extra_after = false;  // uchar properties around the list
};

template <class T>
void put(std::string& out, T v, bool big) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if (big) std::reverse(b, b + sizeof v);
  out.append(b, sizeof v);
}

const double kPos[4][3] = {{0.5, -1.25, 3.0}, {1e6 + 0.125, 2.0, -0.0}, {-7.5, 0.0, 1.0 / 3.0}, {2.5, 2.5, 2.5}};

// Records: a triangle, a quad, a triangle with index -1, one with index 4 (= the vertex count),
// a 2-index face, a triangle.
const std::vector<std::vector<int64_t>> kFaces = {{0, 1, 2}, {0, 1, 2, 3}, {0, -1, 2}, {1, 4, 2}, {3, 1}, {1, 2, 3}};

std::string make_file(const Layout& L) {
  std::string h = "ply\nformat ";
  h += L.big_endian ? "binary_big_endian" : "binary_little_endian";
  h += " 1.0\nelement vertex 4\n";
  const std::string t = L.double_xyz ? "double" : "float";
  h += "property " + t + " x\nproperty " + t + " y\n";
  if (L.xyz_apart) h += "property uchar gap\n";
  h += "property " + t + " z\nelement face " + std::to_string(kFaces.size()) + "\n";
  if (L.extra_before) h += "property uchar flags\n";
  h += "property list " + L.count_type + " " + L.index_type + " vertex_indices\n";
  if (L.extra_after) h += "property uchar filled\n";
  h += "end_header\n";
  std::string body;
  for (const auto& p : kPos)
    for (int c = 0; c < 3; ++c) {
      if (L.double_xyz) put<double>(body, p[c], L.big_endian);
      else put<float>(body, static_cast<float>(p[c]), L.big_endian);
      if (c == 1 && L.xyz_apart) put<uint8_t>(body, 7, false);
    }
  for (const auto& f : kFaces) {
    if (L.extra_before) put<uint8_t>(body, 9, false);
    if (L.count_type == "uchar") put<uint8_t>(body, static_cast<uint8_t>(f.size()), false);
    else put<uint16_t>(body, static_cast<uint16_t>(f.size()), L.big_endian);
    for (int64_t i : f) {
      if (L.index_type == "int") put<int32_t>(body, static_cast<int32_t>(i), L.big_endian);
      else put<uint32_t>(body, static_cast<uint32_t>(i), L.big_endian);
    }
    if (L.extra_after) put<uint8_t>(body, 1, false);
  }
  return h + body;
}

}  // namespace

TEST_CASE("mapped ply: positions and triangles for every record layout, direct or not", "[ply]") {
  std::vector<Layout> layouts;
  for (bool big : {false, true})
    for (bool dbl : {false, true})
      for (const char* idx : {"int", "uint"})
        for (const char* count : {"uchar", "ushort"}) {
          Layout L;
          L.big_endian = big, L.double_xyz = dbl, L.index_type = idx, L.count_type = count;
          L.name = std::string(big ? "be" : "le") + (dbl ? " double" : " float") + " " + count + " " + idx;
          layouts.push_back(L);
        }
  for (int variant = 0; variant < 4; ++variant) {
    Layout L;
    L.xyz_apart = variant == 0;
    L.extra_before = variant == 1 || variant == 3;
    L.extra_after = variant == 2 || variant == 3;
    L.name = "le float uchar int, variant " + std::to_string(variant);
    layouts.push_back(L);
  }
  gftest::TempDir dir;
  for (const Layout& L : layouts) {
    INFO(L.name);
    const std::string path = dir.file("m.ply");
    std::ofstream(path, std::ios::binary) << make_file(L);
    const gravifix::MappedPly m(path, dir.path().string());
    REQUIRE(m.vertex_count() == 4);
    for (uint64_t v = 0; v < 4; ++v) {
      double p[3];
      m.position(v, p);
      for (int c = 0; c < 3; ++c) {
        const double want = L.double_xyz ? kPos[v][c] : double(static_cast<float>(kPos[v][c]));
        CHECK(gftest::same_bits(p[c], want));
      }
    }
    std::vector<uint32_t> tris;
    std::vector<uint64_t> firsts;
    const gravifix::FaceStreamStats st = m.for_each_triangle_block(
        [&](uint64_t first, const uint32_t* t, std::size_t n) {
          firsts.push_back(first);
          tris.insert(tris.end(), t, t + 3 * n);
        },
        2);  // blocks of 2 records: a block boundary after a direct and after a general record
    CHECK(tris == std::vector<uint32_t>{0, 1, 2, 0, 1, 2, 0, 2, 3, 1, 2, 3});
    CHECK(st.records == kFaces.size());
    CHECK(st.triangles == 4);
    CHECK(st.polygons_triangulated == 1);
    CHECK(st.invalid_faces == 2);
    CHECK(st.faces_too_short == 1);
    CHECK(firsts.front() == 0);
  }
}

TEST_CASE("mapped ply: a body cut inside a triangle record is an error naming the record", "[ply]") {
  gftest::TempDir dir;
  Layout L;
  std::string bytes = make_file(L);
  bytes.resize(bytes.size() - 3);  // inside the last record's indices
  const std::string path = dir.file("cut.ply");
  std::ofstream(path, std::ios::binary) << bytes;
  const gravifix::MappedPly m(path, dir.path().string());
  try {
    m.for_each_triangle_block([](uint64_t, const uint32_t*, std::size_t) {});
    FAIL("no error");
  } catch (const std::exception& e) {
    CHECK_THAT(e.what(), Catch::Contains("face record 5"));
  }
}
