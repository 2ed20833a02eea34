// STL and OBJ inputs (stream/mesh_formats.hpp): the same mesh, clean mesh and levels as the PLY
// they were written from; OBJ's forms (colour, v/vt/vn corners, negative indices, polygons,
// texture coordinates and seams); the bad-input rules (clear errors naming the file and line,
// bounded cost, nothing left behind); the commands and batch on a folder mixing the three.
#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/vertex_normals.hpp"
#include "sample/scan_sample.hpp"
#include "sample/mesh_exports.hpp"
#include "simplify/guarded_simplify.hpp"
#include "simplify/qem_simplify.hpp"
#include "simplify/seam_locks.hpp"
#include "core/errors.hpp"
#include "stream/mapped_ply.hpp"
#include "stream/mesh_formats.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using gravifix::IndexedMesh;

namespace {

namespace fs = std::filesystem;

IndexedMesh sample(uint64_t faces) {
  gravifix::ScanSampleOptions o = gravifix::scan_sample_options_for_faces(faces);
  o.defects = true;
  o.seed = 7;
  return gravifix::make_scan_sample(o);
}

using Tri = std::array<double, 9>;

// A mesh's triangles by their corners' coordinates, each rotated to start at its smallest corner
// (orientation kept), sorted: what must be equal whatever the vertex numbering.
std::vector<Tri> triangle_set(const IndexedMesh& m) {
  std::vector<Tri> out(m.face_count());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    std::array<std::array<double, 3>, 3> c;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[k][a] = m.positions[3 * std::size_t(m.triangles[3 * f + k]) + a];
    const int first = int(std::min_element(c.begin(), c.end()) - c.begin());
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) out[f][3 * k + a] = c[(first + k) % 3][a];
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Each vertex's position and colour, sorted (a numbering-free view of the vertex arrays).
std::vector<std::array<double, 7>> vertex_set(const IndexedMesh& m) {
  std::vector<std::array<double, 7>> out(m.vertex_count());
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    out[v] = {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2], 0, 0, 0, 0};
    if (m.has_colors())
      for (int k = 0; k < 4; ++k) out[v][3 + k] = m.colors[4 * v + k];
  }
  std::sort(out.begin(), out.end());
  return out;
}

void check_same_mesh(const IndexedMesh& a, const IndexedMesh& b) {
  CHECK(a.positions == b.positions);
  CHECK(a.colors == b.colors);
  CHECK(a.triangles == b.triangles);
  CHECK(a.double_precision == b.double_precision);
}

struct Files {
  std::string ply, obj, stl, ascii_stl;
};

Files write_all(const gftest::TempDir& dir, const IndexedMesh& m, const std::string& stem = "s") {
  Files f{dir.file(stem + ".ply"), dir.file(stem + ".obj"), dir.file(stem + ".stl"), dir.file(stem + "_ascii.stl")};
  gravifix::write_ply(f.ply, m);
  gravifix::write_obj(f.obj, m);
  gravifix::write_stl_binary(f.stl, m);
  gravifix::write_stl_ascii(f.ascii_stl, m);
  return f;
}

struct Run {
  int exit_code = -1;
  std::string out, err;
};

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// `gravifix <args>` in `cwd` with TMPDIR set to `tmp` (where read_ply's spills go); stdout and
// stderr into `scratch`.
Run run_gravifix(const std::string& cwd, const std::string& args, const std::string& tmp, const gftest::TempDir& scratch) {
  const std::string out = scratch.file("stdout.txt"), err = scratch.file("stderr.txt");
  const std::string cmd = "cd " + quoted(cwd) + " && TMPDIR=" + quoted(tmp) + " " + quoted(GRAVIFIX_BINARY) + " " +
                          args + " >" + quoted(out) + " 2>" + quoted(err);
  const int status = std::system(cmd.c_str());
  Run r;
  REQUIRE(status != -1);
  REQUIRE(WIFEXITED(status));
  r.exit_code = WEXITSTATUS(status);
  r.out = gftest::read_bytes(out);
  r.err = gftest::read_bytes(err);
  return r;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> n;
  for (const auto& e : fs::directory_iterator(dir)) n.push_back(e.path().filename().string());
  std::sort(n.begin(), n.end());
  return n;
}

// The error read_ply throws for `path`, with a fresh spill folder that must be empty afterwards.
std::string read_error(const gftest::TempDir& dir, const std::string& path, bool strict = false) {
  const fs::path spill = dir.path() / "spill";
  fs::create_directories(spill);
  gravifix::ReadOptions o;
  o.temp_dir = spill.string();
  o.strict_indices = strict;
  std::string what;
  try {
    gravifix::read_ply(path, o);
  } catch (const gravifix::InputError& e) {
    what = e.what();
  }
  CHECK(names_in(spill).empty());
  // The out-of-core reader refuses it too, leaving nothing.
  bool mapped_threw = false;
  try {
    gravifix::MappedPly m(path, spill.string());
  } catch (const gravifix::InputError&) {
    mapped_threw = true;
  }
  if (!strict) CHECK(mapped_threw == !what.empty());  // (it has no strict mode: it drops and counts)
  CHECK(names_in(spill).empty());
  return what;
}

}  // namespace

TEST_CASE("formats: STL and OBJ of a sample read as its PLY does", "[formats]") {
  gftest::TempDir dir;
  const IndexedMesh m = sample(20000);
  const Files f = write_all(dir, m);
  const gravifix::PlyData ply = gravifix::read_ply(f.ply);
  const gravifix::PlyData obj = gravifix::read_ply(f.obj);
  // OBJ keeps vertices, their order, colours (as 0..1 floats) and faces: the very same mesh.
  check_same_mesh(ply.mesh, obj.mesh);
  CHECK(std::string(obj.stats.converted_from) == "OBJ");
  CHECK(obj.stats.file_bytes == fs::file_size(f.obj));
  for (const std::string& stl_path : {f.stl, f.ascii_stl}) {
    INFO(stl_path);
    const gravifix::PlyData stl = gravifix::read_ply(stl_path);
    CHECK(std::string(stl.stats.converted_from) == "STL");
    // A soup welded as clean welds: face f has face f's corner coordinates; no colour.
    REQUIRE(stl.mesh.face_count() == ply.mesh.face_count());
    CHECK_FALSE(stl.mesh.has_colors());
    bool corners_equal = true;
    for (std::size_t c = 0; c < ply.mesh.triangles.size(); ++c)
      for (int a = 0; a < 3; ++a)
        corners_equal = corners_equal && gftest::same_bits(stl.mesh.positions[3 * std::size_t(stl.mesh.triangles[c]) + a],
                                                           ply.mesh.positions[3 * std::size_t(ply.mesh.triangles[c]) + a]);
    CHECK(corners_equal);
    // One vertex per distinct used position: the duplicate vertices of the sample are welded and the
    // unreferenced ones are not in an STL at all.
    std::vector<std::array<double, 3>> used;
    for (uint32_t v : ply.mesh.triangles)
      used.push_back({ply.mesh.positions[3 * std::size_t(v)], ply.mesh.positions[3 * std::size_t(v) + 1],
                      ply.mesh.positions[3 * std::size_t(v) + 2]});
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    CHECK(stl.mesh.vertex_count() == used.size());
    CHECK(gravifix::diagnose_mesh(stl.mesh).duplicate_vertices == 0);
  }
  // read_ply_header gives what the file declares, for planning.
  CHECK(gravifix::read_ply_header(f.stl).element("face")->count == m.face_count());
  CHECK(gravifix::read_ply_header(f.stl).element("vertex")->count == 3 * m.face_count());
  CHECK(gravifix::read_ply_header(f.ascii_stl).element("face")->count == m.face_count());
  CHECK(gravifix::read_ply_header(f.obj).element("vertex")->count == m.vertex_count());
  CHECK(gravifix::read_ply_header(f.obj).element("face")->count == m.face_count());
}

TEST_CASE("formats: STL and OBJ give the PLY's clean mesh and levels", "[formats]") {
  gftest::TempDir dir;
  const Files f = write_all(dir, sample(20000));
  const gravifix::CleanResult ply = gravifix::clean_mesh(gravifix::read_ply(f.ply).mesh);
  REQUIRE(ply.log.success);
  gravifix::SimplifyOptions so;
  so.targets = {4000, 1500};
  const gravifix::SimplifyResult ply_levels = gravifix::simplify_mesh(ply.mesh, so);
  REQUIRE(ply_levels.levels.size() == 2);
  {
    const gravifix::CleanResult obj = gravifix::clean_mesh(gravifix::read_ply(f.obj).mesh);
    check_same_mesh(ply.mesh, obj.mesh);
    const gravifix::SimplifyResult levels = gravifix::simplify_mesh(obj.mesh, so);
    REQUIRE(levels.levels.size() == 2);
    for (int l = 0; l < 2; ++l) check_same_mesh(ply_levels.levels[l].mesh, levels.levels[l].mesh);
  }
  for (const std::string& stl_path : {f.stl, f.ascii_stl}) {
    INFO(stl_path);
    const gravifix::CleanResult stl = gravifix::clean_mesh(gravifix::read_ply(stl_path).mesh);
    CHECK(stl.log.success);
    // The same surface: the same triangles by coordinates and the same vertex positions; the
    // numbering may differ (the STL's vertices are numbered by first use), and STL has no colour.
    CHECK(stl.mesh.vertex_count() == ply.mesh.vertex_count());
    CHECK(triangle_set(stl.mesh) == triangle_set(ply.mesh));
    IndexedMesh ply_plain = ply.mesh;
    ply_plain.colors.clear();
    CHECK(vertex_set(stl.mesh) == vertex_set(ply_plain));
    CHECK(stl.mesh.face_flags == ply.mesh.face_flags);
    const gravifix::SimplifyResult levels = gravifix::simplify_mesh(stl.mesh, so);
    REQUIRE(levels.levels.size() == 2);
    for (int l = 0; l < 2; ++l) {
      CHECK(levels.levels[l].mesh.vertex_count() == ply_levels.levels[l].mesh.vertex_count());
      CHECK(triangle_set(levels.levels[l].mesh) == triangle_set(ply_levels.levels[l].mesh));
    }
  }
}

TEST_CASE("formats: OBJ forms: colour, w, v/vt/vn corners, negative indices, polygons, comments", "[formats]") {
  gftest::TempDir dir;
  const std::string path = dir.file("forms.obj");
  gftest::write_bytes(path,
                      "# a comment\r\n"
                      "mtllib x.mtl\n"
                      "o square\n"
                      "v 0 0 0 1 0 0\n"
                      "v 1 0 0 0 1 0\n"
                      "v +1 1 0 0 0 1\n"
                      "v 0 1 0 0.5 0.5 0.5\n"
                      "v 2 0 0 1 1 1\n"
                      "vn 0 0 1\n"
                      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5\n"
                      "usemtl m\ns off\ng part\n"
                      "f 1/1/1 2/2/1 3/3/1 4/4/1\n"      // a quad: two triangles of the fan from corner 1
                      "f -4//1 5//1 -3//1\n"               // relative indices, v//vn
                      "f 1 2\n"                            // too short: dropped and counted by the reader
                      "f 1 2 9\n"                          // past the last vertex: dropped and counted
                      "l 1 2\np 3\n");
  const gravifix::PlyData d = gravifix::read_ply(path);
  CHECK(d.mesh.vertex_count() == 5);
  CHECK(d.mesh.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 1, 4, 2});
  CHECK(d.stats.polygons_triangulated == 1);
  CHECK(d.stats.faces_too_short == 1);
  CHECK(d.stats.invalid_faces == 1);
  REQUIRE(d.mesh.has_colors());
  CHECK(std::vector<uint8_t>(d.mesh.colors.begin(), d.mesh.colors.begin() + 8) ==
        std::vector<uint8_t>{255, 0, 0, 255, 0, 255, 0, 255});
  CHECK(d.mesh.colors[4 * 3] == 128);  // 0.5 * 255 rounded
  CHECK_FALSE(d.mesh.double_precision);  // every coordinate is a float as written
  // Texture coordinates: the vertices the quad uses have one each; 5 has none (0 0).
  const gravifix::PlyElement* v = d.header.element("vertex");
  REQUIRE(v);
  CHECK(v->find("texture_u") >= 0);
  CHECK(v->find("texture_v") >= 0);

  SECTION("strict: an index out of range is an error naming the line") {
    const std::string what = read_error(dir, path, true);
    CHECK_THAT(what, Contains("forms.obj: line 21: face corner \"9\" refers to a vertex out of the 5 defined so far"));
  }
  SECTION("0..255 colours and the w coordinate") {
    const std::string p2 = dir.file("bytes.obj");
    gftest::write_bytes(p2, "v 0 0 0 255 128 0\nv 1 0 0 1\nv 0 1 0 0 0 255\nf 1 2 3\n");
    const gravifix::PlyData e = gravifix::read_ply(p2);
    REQUIRE(e.mesh.has_colors());
    CHECK(std::vector<uint8_t>(e.mesh.colors.begin(), e.mesh.colors.end()) ==
          std::vector<uint8_t>{255, 128, 0, 255, 255, 255, 255, 255, 0, 0, 255, 255});  // none: white
  }
  SECTION("digits a float cannot hold keep double coordinates") {
    const std::string p3 = dir.file("geo.obj");
    gftest::write_bytes(p3, "v 4123456.789 512345.678 12.5\nv 4123457.789 512345.678 12.5\nv 4123456.789 512346.678 12.5\nf 1 2 3\n");
    const gravifix::PlyData e = gravifix::read_ply(p3);
    CHECK(e.mesh.double_precision);
    CHECK(e.mesh.positions[0] == 4123456.789);
    // Found only at the third vertex: the earlier ones are read again as doubles too.
    const std::string p4 = dir.file("late.obj");
    gftest::write_bytes(p4, "v 0.1 0 0\nv 1 0.3 0\nv 0 1 4123456.789\nf 1 2 3\n");
    const gravifix::PlyData late = gravifix::read_ply(p4);
    CHECK(late.mesh.double_precision);
    CHECK(late.mesh.positions == std::vector<double>{0.1, 0, 0, 1, 0.3, 0, 0, 1, 4123456.789});
  }
}

TEST_CASE("formats: OBJ normals: vn read as nx ny nz per vertex", "[formats][attributes]") {
  gftest::TempDir dir;
  auto normal = [](const gravifix::PlyData& d, std::size_t v) {
    const gravifix::NormalFields nf = gravifix::normal_fields(d.mesh.attributes);
    REQUIRE(nf.present());
    std::array<float, 3> n;
    for (int a = 0; a < 3; ++a) n[a] = float(gravifix::get_value(d.mesh.attributes, d.mesh.attributes.of(v), nf.axis[a]));
    return n;
  };
  SECTION("one normal per position: its floats as written; several: their unit mean; none: 0 0 0") {
    const std::string path = dir.file("n.obj");
    gftest::write_bytes(path,
                        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nvt 0.5 0.5\n"
                        "vn 0.1 0.2 0.97467943\nvn 0 0 1\nvn 1 0 0\nvn 0 0 1\n"
                        "f 1//1 2//2 3//4\n"     // vn 2 and 4 are the same value: vertex 2 has one normal
                        "f 1//1 3//2 4//3\n"     // vertex 3 named vn 4 and vn 2 (one value); 4: vn 3
                        "f 2/1/3 3/1 5\n");      // vertex 2 now also vn 3: two values; 5 none
    const gravifix::PlyData d = gravifix::read_ply(path);
    REQUIRE(d.mesh.vertex_count() == 5);
    CHECK(normal(d, 0) == std::array<float, 3>{0.1f, 0.2f, 0.97467943f});
    const float h = float(1 / std::sqrt(2.0));
    CHECK(normal(d, 1) == std::array<float, 3>{h, 0, h});  // (0 0 1 + 1 0 0) / |..|
    CHECK(normal(d, 2) == std::array<float, 3>{0, 0, 1});
    CHECK(normal(d, 3) == std::array<float, 3>{1, 0, 0});
    CHECK(normal(d, 4) == std::array<float, 3>{0, 0, 0});
    const gravifix::PlyElement* v = d.header.element("vertex");
    REQUIRE(v);
    CHECK(v->find("texture_u") > v->find("nz"));  // x y z [colour] nx ny nz [texture_u texture_v]
  }
  SECTION("an OBJ written from a PLY with normals reads back the PLY's bytes") {
    IndexedMesh m = sample(20000);
    gravifix::add_normal_attributes(m);
    gravifix::recompute_normals(m);
    const Files f = write_all(dir, m);
    const gravifix::PlyData ply = gravifix::read_ply(f.ply), obj = gravifix::read_ply(f.obj);
    REQUIRE(obj.mesh.attributes.same_layout(ply.mesh.attributes));
    CHECK(obj.mesh.attributes.bytes == ply.mesh.attributes.bytes);
    CHECK(obj.mesh.positions == ply.mesh.positions);
    CHECK(obj.mesh.triangles == ply.mesh.triangles);
  }
  SECTION("a normal that is not a number names the line") {
    const std::string path = dir.file("badn.obj");
    gftest::write_bytes(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 x 1\nf 1//1 2//1 3//1\n");
    CHECK_THAT(read_error(dir, path), Contains("badn.obj: line 4: normal value \"x\" is not a number"));
    gftest::write_bytes(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//z 3//1\n");
    CHECK_THAT(read_error(dir, path), Contains("badn.obj: line 5: face corner \"2//z\" has a normal index that is not a number"));
  }
}

namespace {

// A latitude-longitude sphere whose texture has a seam at longitude 0 (u = 0 on one side, 1 on the
// other) and at both poles (one u per face): a closed surface whose OBJ vertices are shared
// across the seam while their texture coordinates are not.
std::string seam_sphere_obj(int rings, int sectors, bool with_texture) {
  std::ostringstream o;
  o.precision(9);
  o << "v 0 0 1\n";
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / sectors;
      o << "v " << float(std::sin(th) * std::cos(ph)) << " " << float(std::sin(th) * std::sin(ph)) << " "
        << float(std::cos(th)) << "\n";
    }
  o << "v 0 0 -1\n";
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= sectors; ++j) o << "vt " << float(double(j) / sectors) << " " << float(1 - double(i) / rings) << "\n";
  const int south = 1 + (rings - 1) * sectors;
  auto v = [&](int i, int j) { return i == 0 ? 0 : i == rings ? south : 1 + (i - 1) * sectors + (j % sectors); };
  auto corner = [&](int i, int j) {
    std::string s = std::to_string(v(i, j) + 1);
    if (with_texture) s += "/" + std::to_string(i * (sectors + 1) + j + 1);
    return s;
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      if (i > 0) o << "f " << corner(i, j) << " " << corner(i + 1, j) << " " << corner(i, j + 1) << "\n";
      if (i + 1 < rings) o << "f " << corner(i, j + 1) << " " << corner(i + 1, j) << " " << corner(i + 1, j + 1) << "\n";
    }
  return o.str();
}

float f32_at(const std::string& bytes, std::size_t at) {
  float x;
  std::memcpy(&x, bytes.data() + at, 4);
  return x;
}

}  // namespace

TEST_CASE("formats: OBJ texture coordinates; a seam vertex is split, and clean and the levels do not tear there",
          "[formats]") {
  gftest::TempDir dir;
  const int rings = 24, sectors = 48;
  const std::string obj = dir.file("sphere.obj"), plain = dir.file("plain.obj");
  gftest::write_bytes(obj, seam_sphere_obj(rings, sectors, true));
  gftest::write_bytes(plain, seam_sphere_obj(rings, sectors, false));
  const uint64_t nv = 2 + uint64_t(rings - 1) * sectors;

  // The spill: one copy per further texture coordinate of a vertex, every corner on the copy of
  // its own coordinate.
  const std::string spill = dir.file("sphere_spill.ply");
  const gravifix::ConvertStats cs = gravifix::convert_to_ply(obj, gravifix::MeshFormat::obj, spill);
  CHECK(cs.texture_coordinates);
  // The seam column (rings - 1 vertices, u = 0 and 1) and each pole (one u per face around it).
  CHECK(cs.seam_copies == uint64_t(rings - 1) + 2 * uint64_t(sectors - 1));
  CHECK(cs.vertices == nv + cs.seam_copies);
  const gravifix::PlyHeader h = gravifix::read_ply_header(spill);
  const gravifix::PlyElement* ve = h.element("vertex");
  REQUIRE(ve);
  REQUIRE(ve->find("texture_u") == 3);
  REQUIRE(ve->fixed_record_size() == 20);
  const std::string bytes = gftest::read_bytes(spill);
  const IndexedMesh split = gravifix::read_ply(spill).mesh;
  const IndexedMesh geometry = gravifix::read_ply(plain).mesh;
  REQUIRE(split.face_count() == geometry.face_count());
  // Every corner's texture coordinate is the one its `f` line names (recomputed here), and its
  // position that of the shared vertex.
  bool uv_ok = true, xyz_ok = true;
  std::size_t f = 0;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sectors; ++j)
      for (int tri = 0; tri < 2; ++tri) {
        if ((tri == 0 && i == 0) || (tri == 1 && i + 1 == rings)) continue;
        const int ci[3][2] = {{i, j + 1}, {i + 1, j}, {i + 1, j + 1}};
        const int cj[3][2] = {{i, j}, {i + 1, j}, {i, j + 1}};
        const auto& c = tri == 0 ? cj : ci;
        for (int k = 0; k < 3; ++k) {
          const uint32_t sv = split.triangles[3 * f + k];
          const std::size_t rec = h.body_offset + 20 * std::size_t(sv);
          uv_ok = uv_ok && f32_at(bytes, rec + 12) == float(double(c[k][1]) / sectors) &&
                  f32_at(bytes, rec + 16) == float(1 - double(c[k][0]) / rings);
          for (int a = 0; a < 3; ++a)
            xyz_ok = xyz_ok && split.positions[3 * sv + a] == geometry.positions[3 * std::size_t(geometry.triangles[3 * f + k]) + a];
        }
        ++f;
      }
  CHECK(f == split.face_count());
  CHECK(uv_ok);
  CHECK(xyz_ok);
  // Split, the sphere has a cut along the seam...
  CHECK(gravifix::diagnose_mesh(split).boundary_edges > 0);

  // ...which clean closes: stage 1 welds every coincident pair, so the copies are one vertex again
  // (keeping the first copy's values) and no seam edge is a boundary; the levels then move that
  // one vertex, so they cannot open the seam either.
  const gravifix::CleanResult c = gravifix::clean_mesh(gravifix::read_ply(obj).mesh);
  const gravifix::CleanResult cg = gravifix::clean_mesh(geometry);
  CHECK(c.log.vertices_welded == cs.seam_copies);
  CHECK(c.mesh.vertex_count() == nv);
  CHECK(triangle_set(c.mesh) == triangle_set(cg.mesh));
  const gravifix::MeshDiagnosis dc = gravifix::diagnose_mesh(c.mesh);
  CHECK(dc.boundary_edges == 0);
  CHECK(dc.shells == 1);
  gravifix::SimplifyOptions so;
  so.targets = {400, 120};
  const gravifix::SimplifyResult levels = gravifix::simplify_mesh(c.mesh, so);
  REQUIRE(levels.levels.size() == 2);
  for (const auto& l : levels.levels) {
    const gravifix::MeshDiagnosis dl = gravifix::diagnose_mesh(l.mesh);
    CHECK(dl.boundary_edges == 0);
    CHECK(dl.shells == 1);
    CHECK(dl.nonmanifold_edges == 0);
  }
  // Texture coordinates travel into the clean mesh (docs/attributes.md): each vertex has, for its
  // input_index (its index in the converted mesh), the spill's texture coordinate bit for bit.
  {
    gftest::TempDir scratch0;
    REQUIRE(run_gravifix(dir.path().string(), "clean sphere.obj --quiet", dir.path().string(), scratch0).exit_code == 0);
    const std::string out = dir.file("sphere_clean.ply");
    const gravifix::PlyHeader oh = gravifix::read_ply_header(out);
    const gravifix::PlyElement* ov = oh.element("vertex");
    REQUIRE(ov);
    auto offset_of = [&](const char* name) {
      std::size_t at = 0;
      for (const auto& p : ov->properties) {
        if (p.name == name) return at;
        at += gravifix::scalar_size(p.type);
      }
      FAIL("no vertex property " << name);
      return at;
    };
    const std::size_t ou = offset_of("texture_u"), ovv = offset_of("texture_v"), oi = offset_of("input_index");
    const std::size_t stride = ov->fixed_record_size();
    const std::string ob = gftest::read_bytes(out);
    bool same = true;
    for (uint64_t v = 0; v < ov->count; ++v) {
      const std::size_t rec = oh.body_offset + v * stride;
      int32_t input = 0;
      std::memcpy(&input, ob.data() + rec + oi, 4);
      REQUIRE(input >= 0);
      const std::size_t src = h.body_offset + 20 * std::size_t(input);
      same = same && std::memcmp(ob.data() + rec + ou, bytes.data() + src + 12, 4) == 0 &&
             std::memcmp(ob.data() + rec + ovv, bytes.data() + src + 16, 4) == 0;
    }
    CHECK(ov->count == nv);
    CHECK(same);
  }
  // The same through `run` (clusters, border band, stitch, global pass).
  gftest::TempDir scratch;
  const Run r = run_gravifix(dir.path().string(), "run sphere.obj --out out --quiet --targets 400 --min-vertices 100 --cluster-faces 500",
                             dir.path().string(), scratch);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  for (const std::string out : {"out/sphere_clean.ply", "out/sphere_400.ply"}) {
    INFO(out);
    const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(gravifix::read_ply(dir.file(out)).mesh);
    CHECK(d.boundary_edges == 0);
    CHECK(d.shells == 1);
  }
}

namespace {

// `m` with coincident vertices made one (the lowest index): the surface a viewer sees once the
// two sides of a texture seam meet.
IndexedMesh welded_by_position(const IndexedMesh& m) {
  std::map<std::array<double, 3>, uint32_t> first;
  IndexedMesh w;
  std::vector<uint32_t> id(m.vertex_count());
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const std::array<double, 3> p{m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
    auto [it, added] = first.try_emplace(p, static_cast<uint32_t>(w.vertex_count()));
    if (added) w.positions.insert(w.positions.end(), p.begin(), p.end());
    id[v] = it->second;
  }
  for (uint32_t v : m.triangles) w.triangles.push_back(id[v]);
  return w;
}

}  // namespace

TEST_CASE("formats: a texture seam split in the spill does not tear in simplification: its copies are locked together",
          "[formats][attributes]") {
  gftest::TempDir dir;
  const int rings = 24, sectors = 48;
  const std::string obj = dir.file("sphere.obj");
  gftest::write_bytes(obj, seam_sphere_obj(rings, sectors, true));
  const IndexedMesh split = gravifix::read_ply(obj).mesh;  // the spill: seam copies not welded
  const std::vector<uint8_t> seam = gravifix::seam_vertices(split);
  REQUIRE(seam.size() == split.vertex_count());
  // The seam column on both sides, and every copy of each pole (one per face around it).
  CHECK(std::count(seam.begin(), seam.end(), 1) == 2 * (rings - 1) + 2 * sectors);
  CHECK(gravifix::seam_vertices(gravifix::read_ply(dir.file("sphere.obj")).mesh) == seam);
  IndexedMesh plain = split;
  plain.attributes = gravifix::PropertyBlock();
  CHECK(gravifix::seam_vertices(plain).empty());  // no texture coordinates: nothing to lock

  const int tex = split.attributes.find("texture_u");
  REQUIRE(tex >= 0);
  auto levels_of = [&](bool lock) {
    gravifix::SimplifyOptions so;
    so.targets = {500, 300};
    so.lock_seams = lock;
    return gravifix::simplify_guarded(split, so);
  };
  const gravifix::SimplifyResult locked = levels_of(true);
  REQUIRE(locked.levels.size() == 2);
  for (const auto& l : locked.levels) {
    INFO("level " << l.target);
    // Every seam copy is still there, with its own texture coordinate...
    std::size_t seam_kept = 0;
    for (std::size_t v = 0; v < l.mesh.vertex_count(); ++v) {
      const uint32_t o = l.original_index[v];
      seam_kept += seam[o];
      CHECK(std::memcmp(l.mesh.attributes.of(v), split.attributes.of(o), split.attributes.stride) == 0);
    }
    CHECK(seam_kept == std::size_t(2 * (rings - 1) + 2 * sectors));
    // ...and the two sides meet: welded by position, the level is a closed surface.
    const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(welded_by_position(l.mesh));
    CHECK(d.boundary_edges == 0);
    CHECK(d.shells == 1);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(l.reached);
  }
  // Without the locks the sides are simplified each on its own and no longer meet: the check
  // above sees the tear.
  const gravifix::SimplifyResult torn = levels_of(false);
  REQUIRE(torn.levels.size() == 2);
  CHECK(gravifix::diagnose_mesh(welded_by_position(torn.levels.back().mesh)).boundary_edges > 0);

  // `simplify` of the OBJ: the level's checks see the sides touching along the seam as the one
  // surface they make (no crossing to repair, which would weld them), so the file keeps them.
  gftest::TempDir scratch;
  const Run r = run_gravifix(dir.path().string(), "simplify sphere.obj --targets 500 --min-vertices 100 --out lv",
                             dir.path().string(), scratch);
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Contains("l500=500/"));
  CHECK_THAT(r.out, !Contains("/r"));  // not repaired
  const IndexedMesh level = gravifix::read_ply(dir.file("lv/sphere_500.ply")).mesh;
  CHECK(level.vertex_count() == 500);
  const std::vector<uint8_t> level_seam = gravifix::seam_vertices(level);
  CHECK(std::count(level_seam.begin(), level_seam.end(), 1) == 2 * (rings - 1) + 2 * sectors);
  const gravifix::MeshDiagnosis d = gravifix::diagnose_mesh(welded_by_position(level));
  CHECK(d.boundary_edges == 0);
  CHECK(d.shells == 1);
}

TEST_CASE("formats: bad STL and OBJ: errors name the file and the line or byte; bounded cost; nothing left",
          "[formats]") {
  gftest::TempDir dir;
  auto write = [&](const std::string& name, const std::string& bytes) {
    gftest::write_bytes(dir.file(name), bytes);
    return dir.file(name);
  };
  // A binary STL claiming 4294967295 triangles in 200 bytes: refused before anything is allocated.
  std::string huge(200, '\0');
  const uint32_t n = UINT32_MAX;
  std::memcpy(&huge[80], &n, 4);
  const double t0 = gftest::cpu_seconds();
  CHECK_THAT(read_error(dir, write("huge.stl", huge)),
             Contains("huge.stl: byte 80: not an STL: the binary header declares 4294967295 triangles, which take "
                      "214748364834 bytes, but the file has 200"));
  CHECK(gftest::cpu_seconds() - t0 < 0.5 * gftest::kBuildSlowdown);
  // Truncated by one byte.
  {
    std::string one(84 + 50, '\0');
    const uint32_t k = 1;
    std::memcpy(&one[80], &k, 4);
    CHECK_THAT(read_error(dir, write("cut.stl", one.substr(0, one.size() - 1))),
               Contains("cut.stl: byte 80: not an STL: the binary header declares 1 triangles, which take 134 bytes, but the file has 133"));
  }
  CHECK_THAT(read_error(dir, write("tiny.stl", "abc")), Contains("tiny.stl: byte 0: not an STL: 3 bytes"));
  CHECK_THAT(read_error(dir, write("empty.stl", "")), Contains("empty.stl: byte 0: not an STL"));
  const std::string facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
  CHECK_THAT(read_error(dir, write("num.stl", "solid x\n" + facet + "facet normal 0 0 1\nouter loop\nvertex 0 0 zz\n")),
             Contains("num.stl: line 11: vertex coordinate \"zz\" is not a number"));
  CHECK_THAT(read_error(dir, write("open.stl", "solid x\n" + facet + "facet normal 0 0 1\nouter loop\nvertex 0 0 0\n")),
             Contains("open.stl: line 11: the file ends inside the facet of line 9"));
  CHECK_THAT(read_error(dir, write("word.stl", "solid x\n" + facet + "banana\n")),
             Contains("word.stl: line 9: unexpected \"banana\""));
  CHECK_THAT(read_error(dir, write("nofacet.stl", "solid x\nendsolid x\n")), Contains("nofacet.stl: an STL with no facets"));
  // OBJ: garbage numbers, bad corners, a huge index, no vertices.
  CHECK_THAT(read_error(dir, write("num.obj", "v 0 0 0\nv 1 0 0\nv 0 1 1e\nf 1 2 3\n")),
             Contains("num.obj: line 3: vertex value \"1e\" is not a number"));
  CHECK_THAT(read_error(dir, write("few.obj", "v 0 0\n")), Contains("few.obj: line 1: a vertex with 2 values"));
  CHECK_THAT(read_error(dir, write("corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 x/1\n")),
             Contains("corner.obj: line 5: face corner \"x/1\" is not v, v/vt, v//vn or v/vt/vn"));
  CHECK_THAT(read_error(dir, write("overflow.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n")),
             Contains("overflow.obj: line 4: face corner"));
  CHECK_THAT(read_error(dir, write("vt.obj", "v 0 0 0\nvt a b\n")),
             Contains("vt.obj: line 2: texture coordinate \"a\" \"b\" is not a number"));
  CHECK_THAT(read_error(dir, write("none.obj", "# nothing\nf 1 2 3\n")), Contains("none.obj: an OBJ with no vertices"));
  // Indices far out of range are counted and dropped, not allocated for.
  const gravifix::PlyData far = gravifix::read_ply(write("far.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 1000000000000\n"));
  CHECK(far.mesh.face_count() == 1);
  CHECK(far.stats.invalid_faces == 1);
  // Binary garbage named .obj: no geometry, refused; garbage named .stl: not an STL.
  std::string noise(5000, '\0');
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = char((i * 2654435761u) >> 13);
  CHECK_THAT(read_error(dir, write("noise.obj", noise)), Contains("noise.obj:"));
  CHECK_THAT(read_error(dir, write("noise.stl", noise)), Contains("noise.stl: byte 80: not an STL"));
  // Found by fuzz_stl_reader: an ascii loop of more than three vertices is a polygon (it overran a
  // triangle's index array); by fuzz_obj_reader: a face line without corners is a face too short.
  {
    const gravifix::PlyData quad = gravifix::read_ply(write(
        "quad.stl", "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\n"
                    "endloop\nendfacet\nendsolid q\n"));
    CHECK(quad.mesh.triangles == std::vector<uint32_t>{0, 1, 2, 0, 2, 3});
    CHECK(quad.stats.polygons_triangulated == 1);
    const gravifix::PlyData bare = gravifix::read_ply(write("bare.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf\n"));
    CHECK(bare.mesh.face_count() == 1);
    CHECK(bare.stats.faces_too_short == 1);
  }
  // A missing file is an IoError naming it.
  CHECK_THAT(read_error(dir, dir.file("missing.obj")), Contains("missing.obj"));
}

TEST_CASE("formats: clean, simplify, run and diagnose take STL and OBJ; bad ones exit 2 leaving nothing", "[formats]") {
  gftest::TempDir dir, scratch, tmp;
  const Files f = write_all(dir, sample(8000));
  const Run ply = run_gravifix(dir.path().string(), "run s.ply --out r_ply --quiet --targets 2000 --min-vertices 1000", tmp.path().string(), scratch);
  REQUIRE(ply.exit_code == 0);
  for (const std::string name : {"s.obj", "s.stl", "s_ascii.stl"}) {
    INFO(name);
    const std::string stem = fs::path(name).stem().string(), out = "r_" + stem + "_" + fs::path(name).extension().string().substr(1);
    const Run r = run_gravifix(dir.path().string(), "run " + name + " --out " + out + " --quiet --targets 2000 --min-vertices 1000",
                               tmp.path().string(), scratch);
    INFO(r.err);
    CHECK(r.exit_code == 0);
    CHECK(names_in(dir.path() / out) ==
          std::vector<std::string>{stem + ".log", stem + ".log.jsonl", stem + ".status", stem + "_2K.ply", stem + "_clean.ply"});
    // The same result: for OBJ the very same status; for STL the same from the cleaning on (the
    // soup arrives welded: its input counts and duplicate vertices differ).
    const std::string status = gftest::read_bytes((dir.path() / out / (stem + ".status")).string());
    const std::string ply_status = gftest::read_bytes((dir.path() / "r_ply" / "s.status").string());
    if (name == "s.obj") CHECK(status == ply_status);
    else CHECK(status.substr(status.find(";dupf=")) == ply_status.substr(ply_status.find(";dupf=")));
    const IndexedMesh level = gravifix::read_ply((dir.path() / out / (stem + "_2K.ply")).string()).mesh;
    const IndexedMesh ply_level = gravifix::read_ply((dir.path() / "r_ply" / "s_2K.ply").string()).mesh;
    CHECK(triangle_set(level) == triangle_set(ply_level));
  }
  CHECK(names_in(tmp.path()).empty());
  // clean and simplify of an OBJ: the outputs are named after its stem.
  REQUIRE(run_gravifix(dir.path().string(), "clean s.obj --quiet", tmp.path().string(), scratch).exit_code == 0);
  CHECK(fs::is_regular_file(dir.path() / "s_clean.ply"));
  CHECK(run_gravifix(dir.path().string(), "simplify s.stl --targets 2000 --min-vertices 1000 --out simp", tmp.path().string(), scratch).exit_code == 0);
  CHECK(fs::is_regular_file(dir.path() / "simp" / "s_2K.ply"));
  const Run diag = run_gravifix(dir.path().string(), "diagnose --csv .", tmp.path().string(), scratch);
  CHECK(diag.exit_code == 0);
  CHECK_THAT(diag.out, Contains("s.obj,yes,,obj,"));
  CHECK_THAT(diag.out, Contains("s.stl,yes,,stl,"));
  CHECK(names_in(tmp.path()).empty());

  // Bad inputs: exit 2, the message names the file and the line, no output and no spill left.
  gftest::TempDir bad;
  gftest::write_bytes(bad.file("b.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 nope\nf 1 2 3\n");
  for (const std::string cmd : {"clean b.obj", "run b.obj --out out", "simplify b.obj", "diagnose b.obj"}) {
    INFO(cmd);
    const Run r = run_gravifix(bad.path().string(), cmd, tmp.path().string(), scratch);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.out + r.err, Contains("b.obj: line 3: vertex value \"nope\" is not a number"));
    std::vector<std::string> left = names_in(bad.path());
    left.erase(std::remove(left.begin(), left.end(), "out"), left.end());
    CHECK(left == std::vector<std::string>{"b.obj"});
    if (fs::exists(bad.path() / "out")) CHECK(names_in(bad.path() / "out").empty());
    CHECK(names_in(tmp.path()).empty());
  }
}

TEST_CASE("formats: batch over a folder mixing PLY, STL and OBJ", "[formats]") {
  gftest::TempDir dir, scratch, tmp;
  fs::create_directories(dir.path() / "in" / "sub");
  gravifix::write_ply(dir.file("in/a.ply"), sample(6000));
  gravifix::write_stl_binary(dir.file("in/b.stl"), sample(7000));
  gravifix::write_obj(dir.file("in/sub/c.obj"), sample(5000));
  gftest::write_bytes(dir.file("in/notes.txt"), "not a mesh\n");
  const Run r = run_gravifix(dir.path().string(),
                             "batch in --out out --targets 1000 --min-vertices 1000 --no-timings --memory-budget 1G --jobs 1",
                             tmp.path().string(), scratch);
  INFO(r.out << r.err);
  CHECK(r.exit_code == 0);
  const std::string csv = gftest::read_bytes(dir.file("out/summary.csv"));
  for (const std::string row : {"a.ply,", "b.stl,", "sub/c.obj,"}) CHECK_THAT(csv, Contains("\n" + row));
  CHECK_THAT(csv, !Contains("notes.txt"));
  for (const std::string file : {"out/a/a_clean.ply", "out/b/b_clean.ply", "out/sub/c/c_clean.ply", "out/a/a_1K.ply",
                                 "out/b/b_1K.ply", "out/sub/c/c_1K.ply"})
    CHECK(fs::is_regular_file(dir.path() / file));
  CHECK(names_in(tmp.path()).empty());
  std::istringstream lines(csv);
  std::string line;
  int done = 0;
  while (std::getline(lines, line)) done += line.find(",done,") != std::string::npos;
  CHECK(done == 3);
  // Each STL / OBJ was converted once, by its diagnose child: the run read that PLY, and wrote what
  // a run converting for itself writes; the converted files are gone.
  for (const std::string log : {"out/b/b.log.jsonl", "out/sub/c/c.log.jsonl"})
    CHECK_THAT(gftest::read_bytes(dir.file(log)), Contains("\"converted\": \"reused\""));
  CHECK_THAT(gftest::read_bytes(dir.file("out/a/a.log.jsonl")), !Contains("\"converted\""));
  const Run direct = run_gravifix(dir.path().string(), "run in/sub/c.obj --out direct --targets 1000 --min-vertices 1000",
                                  tmp.path().string(), scratch);
  REQUIRE(direct.exit_code == 0);
  CHECK_THAT(gftest::read_bytes(dir.file("direct/c.log.jsonl")), Contains("\"converted\": \"here\""));
  for (const std::string f : {"c_clean.ply", "c_1K.ply"})
    CHECK(gftest::read_bytes(dir.file("direct/" + f)) == gftest::read_bytes(dir.file("out/sub/c/" + f)));
  for (const auto& e : fs::recursive_directory_iterator(dir.path() / "out"))
    CHECK(e.path().filename().string().find("converted") == std::string::npos);
}
