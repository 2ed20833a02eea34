// Every measured attribute survives: the scanner's vertex properties (normals, scalar fields,
// texture coordinates, custom integers), raw, through `clean`, `run` and every level; the
// vertices cleaning makes follow the documented rules; extra elements are copied through.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "sample/defect_injector.hpp"
#include "mesh/clean.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/vertex_normals.hpp"
#include "pipeline/run_pipeline.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using gravifix::IndexedMesh;
using gravifix::PlyScalar;
using gravifix::PropertyBlock;

namespace {

// The properties the sample carries beyond x y z and colour, in file order.
const std::vector<std::pair<std::string, PlyScalar>> kSampleProperties = {
    {"nx", PlyScalar::float32},        {"ny", PlyScalar::float32},        {"nz", PlyScalar::float32},
    {"confidence", PlyScalar::float32}, {"intensity", PlyScalar::float64}, {"segment", PlyScalar::uint8},
    {"texture_u", PlyScalar::float32},  {"texture_v", PlyScalar::float32}};

// A scan-like sample with defects (cleaning removes faces and fills the holes with new vertices),
// colour, the properties above with random values, and two face properties.
IndexedMesh attributed_sample(uint64_t faces, uint64_t seed) {
  IndexedMesh m = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(faces));
  auto opt = gravifix::inject::InjectionOptions::all(2, seed);
  opt.count(gravifix::inject::DefectKind::out_of_range_index) = 0;  // not writable as a valid PLY
  gravifix::inject::inject_defects(m, opt);
  REQUIRE(m.has_colors());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  PropertyBlock& a = m.attributes;
  for (const auto& [name, type] : kSampleProperties) a.add(name, type);
  a.bytes.resize(m.vertex_count() * a.stride);
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    double n[3] = {u(rng), u(rng), u(rng) + 3};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int c = 0; c < 3; ++c) gravifix::set_value(a, a.of(v), c, n[c] / len);
    gravifix::set_value(a, a.of(v), 3, 0.5 + 0.5 * u(rng));
    gravifix::set_value(a, a.of(v), 4, 1000 * u(rng));
    gravifix::set_value(a, a.of(v), 5, double(1 + rng() % 200));  // never 0: the made vertices' value
    gravifix::set_value(a, a.of(v), 6, 0.5 + 0.5 * u(rng));
    gravifix::set_value(a, a.of(v), 7, 0.5 + 0.5 * u(rng));
  }
  PropertyBlock& fa = m.face_attributes;
  fa.add("facet", PlyScalar::int32);
  fa.add("weight", PlyScalar::float32);
  fa.bytes.resize(m.face_count() * fa.stride);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    gravifix::set_value(fa, fa.of(f), 0, double(f + 1));
    gravifix::set_value(fa, fa.of(f), 1, 0.25 + u(rng));
  }
  return m;
}

// Elements a scanner writes besides vertex and face: a camera record and a range grid (lists).
std::vector<gravifix::RawElement> scanner_elements() {
  gravifix::PlyElement cam{"camera", 1, {}};
  for (const char* n : {"view_px", "view_py", "view_pz", "focal"}) cam.properties.push_back({n, false, PlyScalar::float32});
  std::vector<char> cb(16);
  const float cv[4] = {1.5f, -2.25f, 100.f, 0.035f};
  std::memcpy(cb.data(), cv, 16);
  gravifix::PlyElement grid{"range_grid", 3, {{"vertex_indices", true, PlyScalar::int32, PlyScalar::uint8}}};
  std::vector<char> gb;
  for (int r = 0; r < 3; ++r) {
    gb.push_back(static_cast<char>(r));  // r indices
    for (int k = 0; k < r; ++k) {
      const int32_t i = 10 * r + k;
      gb.insert(gb.end(), reinterpret_cast<const char*>(&i), reinterpret_cast<const char*>(&i) + 4);
    }
  }
  return {{cam, cb}, {grid, gb}};
}

double value(const PropertyBlock& b, std::size_t item, const std::string& name) {
  const int p = b.find(name);
  REQUIRE(p >= 0);
  return gravifix::get_value(b, b.of(item), p);
}

// Every vertex of `out` (whose attributes hold the input's and then input_index, created) is
// either an input vertex with exactly its bytes (position, colour, attributes) or a made vertex
// following the rules. Returns the number of made vertices.
std::size_t check_against_input(const IndexedMesh& out, const IndexedMesh& in, const std::string& what) {
  INFO(what);
  const PropertyBlock& a = out.attributes;
  const PropertyBlock& ia = in.attributes;
  REQUIRE(a.properties.size() == ia.properties.size() + 2);
  for (std::size_t p = 0; p < ia.properties.size(); ++p) {
    CHECK(a.properties[p].name == ia.properties[p].name);
    CHECK(a.properties[p].type == ia.properties[p].type);
  }
  CHECK(a.properties[ia.properties.size()].name == "input_index");
  CHECK(a.properties[ia.properties.size() + 1].name == "created");
  REQUIRE(a.bytes.size() == out.vertex_count() * a.stride);
  double lo[8], hi[8];
  for (int p = 0; p < 8; ++p) lo[p] = INFINITY, hi[p] = -INFINITY;
  for (std::size_t v = 0; v < in.vertex_count(); ++v)
    for (int p = 0; p < 8; ++p) {
      const double x = gravifix::get_value(ia, ia.of(v), p);
      lo[p] = std::min(lo[p], x), hi[p] = std::max(hi[p], x);
    }
  std::size_t made = 0, wrong = 0, bad_rule = 0;
  for (std::size_t v = 0; v < out.vertex_count(); ++v) {
    const double index = value(a, v, "input_index");
    if (value(a, v, "created") == 0) {
      const auto i = static_cast<std::size_t>(index);
      if (index < 0 || i >= in.vertex_count()) {
        ++wrong;
        continue;
      }
      bool same = std::memcmp(a.of(v), ia.of(i), ia.stride) == 0;
      for (int c = 0; c < 3; ++c) same &= static_cast<float>(out.positions[3 * v + c]) == static_cast<float>(in.positions[3 * i + c]);
      same &= std::equal(&out.colors[4 * v], &out.colors[4 * v] + 4, &in.colors[4 * i]);
      wrong += !same;
      continue;
    }
    ++made;
    bool ok = index == -1;
    double len2 = 0;
    for (int c = 0; c < 3; ++c) len2 += std::pow(gravifix::get_value(a, a.of(v), c), 2);
    ok &= std::abs(std::sqrt(len2) - 1) < 1e-5;  // recomputed from the surface, unit length
    ok &= value(a, v, "segment") == 0;          // integers: 0
    for (int p : {3, 4, 6, 7}) {                // floating point: a mean of input values
      const double x = gravifix::get_value(a, a.of(v), p);
      ok &= x >= lo[p] && x <= hi[p];
    }
    bad_rule += !ok;
  }
  CHECK(wrong == 0);
  CHECK(bad_rule == 0);
  return made;
}

// The vertex normal of `m` at v from its faces, area-weighted, unit length.
std::array<double, 3> surface_normal(const IndexedMesh& m, std::size_t v) {
  std::array<double, 3> s{0, 0, 0};
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    if (t[0] != v && t[1] != v && t[2] != v) continue;
    const double *p = &m.positions[3 * t[0]], *q = &m.positions[3 * t[1]], *r = &m.positions[3 * t[2]];
    const double a[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, b[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    s[0] += a[1] * b[2] - a[2] * b[1], s[1] += a[2] * b[0] - a[0] * b[2], s[2] += a[0] * b[1] - a[1] * b[0];
  }
  const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  for (double& x : s) x /= len;
  return s;
}

// The made vertices' normals are their surface's (so the rule is a recomputation, not a blend).
void check_made_normals(const IndexedMesh& out) {
  std::size_t checked = 0, off = 0;
  for (std::size_t v = 0; v < out.vertex_count() && checked < 200; ++v) {
    if (value(out.attributes, v, "created") == 0) continue;
    const auto n = surface_normal(out, v);
    for (int c = 0; c < 3; ++c) off += std::abs(gravifix::get_value(out.attributes, out.attributes.of(v), c) - n[c]) > 1e-5;
    ++checked;
  }
  CHECK(checked > 0);
  CHECK(off == 0);
}

int level_orig_index(const gravifix::PlyData& level, std::vector<int32_t>& orig) {
  const int p = level.mesh.attributes.find("orig_index");
  REQUIRE(p >= 0);
  orig.resize(level.mesh.vertex_count());
  for (std::size_t v = 0; v < orig.size(); ++v)
    orig[v] = static_cast<int32_t>(gravifix::get_value(level.mesh.attributes, level.mesh.attributes.of(v), p));
  return p;
}

// A level carries the clean mesh's attributes of the vertex its orig_index names, bit for bit.
void check_level(const std::string& path, const IndexedMesh& clean, const IndexedMesh& in) {
  INFO(path);
  const gravifix::PlyData level = gravifix::read_ply(path);
  CHECK(level.extra_elements.empty());  // the scanner's other elements go to the clean mesh only
  std::vector<int32_t> orig;
  level_orig_index(level, orig);
  const PropertyBlock& la = level.mesh.attributes;
  const PropertyBlock& ca = clean.attributes;
  REQUIRE(la.stride == ca.stride + 4);  // + orig_index, written after the attributes
  for (std::size_t p = 0; p < ca.properties.size(); ++p) CHECK(la.properties[p].name == ca.properties[p].name);
  std::size_t wrong = 0;
  for (std::size_t v = 0; v < orig.size(); ++v)
    wrong += orig[v] < 0 || std::size_t(orig[v]) >= clean.vertex_count() ||
             std::memcmp(la.of(v), ca.of(std::size_t(orig[v])), ca.stride) != 0;
  CHECK(wrong == 0);
  // And so, through input_index, the input's.
  IndexedMesh copy = level.mesh;
  copy.attributes = ca.layout();
  for (std::size_t v = 0; v < orig.size(); ++v) copy.attributes.bytes.insert(copy.attributes.bytes.end(), la.of(v), la.of(v) + ca.stride);
  check_against_input(copy, in, path + " against the input");
}

// The face properties of `out` (a clean mesh, or a level with `orig` naming its clean vertices):
// a face with a facet value is an input face that survived (facet = input face + 1), its bytes
// the input's and its corners the input face's (by position: welding may have renumbered them);
// a face made or changed has 0 in every property. Returns the faces that kept their values.
std::size_t check_face_values(const IndexedMesh& out, const IndexedMesh& positions_of, const std::vector<int32_t>* orig,
                              const IndexedMesh& in, const std::string& what) {
  INFO(what);
  const PropertyBlock& fa = out.face_attributes;
  REQUIRE(fa.items() == out.face_count());
  REQUIRE(fa.same_layout(in.face_attributes));
  auto corner = [&](std::size_t v) {
    const std::size_t c = orig ? std::size_t((*orig)[v]) : v;
    return std::array<double, 3>{positions_of.positions[3 * c], positions_of.positions[3 * c + 1], positions_of.positions[3 * c + 2]};
  };
  std::size_t kept = 0, bad = 0;
  for (std::size_t f = 0; f < out.face_count(); ++f) {
    const double facet = value(fa, f, "facet");
    if (facet == 0) {
      bad += value(fa, f, "weight") != 0;
      continue;
    }
    const auto i = static_cast<std::size_t>(facet) - 1;
    if (facet < 1 || i >= in.face_count() || std::memcmp(fa.of(f), in.face_attributes.of(i), fa.stride) != 0) {
      ++bad;
      continue;
    }
    std::vector<std::array<double, 3>> a, b;
    for (int k = 0; k < 3; ++k) {
      a.push_back(corner(out.triangles[3 * f + k]));
      const uint32_t v = in.triangles[3 * i + k];
      b.push_back({in.positions[3 * v], in.positions[3 * v + 1], in.positions[3 * v + 2]});
    }
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    bad += a != b;
    ++kept;
  }
  CHECK(bad == 0);
  return kept;
}

std::vector<char> element_bytes(const gravifix::PlyData& d, const std::string& name) {
  for (const auto& e : d.extra_elements)
    if (e.element.name == name) return e.bytes;
  FAIL("no element " << name);
  return {};
}

// `in` with the scanner's extra elements, written as tmp/scan.ply; its path.
std::string write_scan(gftest::TempDir& tmp, const IndexedMesh& in) {
  const std::string input = tmp.file("scan.ply");
  const std::vector<gravifix::RawElement> extra = scanner_elements();
  gravifix::WriteOptions wo;
  wo.extra_elements = &extra;
  gravifix::write_ply(input, in, wo);
  return input;
}

}  // namespace

TEST_CASE("attributes: the reader keeps every scalar property raw in every encoding", "[attributes]") {
  using gftest::GenElement;
  GenElement v{"vertex",
               {{"x", "float", ""}, {"nx", "float", ""}, {"y", "float", ""}, {"z", "float", ""}, {"red", "uchar", ""},
                {"green", "uchar", ""}, {"blue", "uchar", ""}, {"confidence", "double", ""}, {"segment", "ushort", ""},
                {"label", "char", ""}, {"id", "int", ""}},
               {}};
  for (int i = 0; i < 4; ++i)
    v.records.push_back({{double(i)}, {0.25 * i}, {double(i % 2)}, {0}, {10}, {20}, {30}, {1.0 / 3 + i}, {double(300 + i)},
                         {double(-i)}, {double(-70000 * i)}});
  GenElement f{"face", {{"vertex_indices", "int", "uchar"}, {"facet", "short", ""}}, {{{0, 1, 2}, {-5}}, {{0, 2, 3, 1}, {7}}}};
  GenElement cam{"camera", {{"focal", "float", ""}, {"k1", "double", ""}}, {{{0.5}, {-1e-3}}}};
  gftest::TempDir tmp;
  std::vector<gravifix::PlyData> read;
  for (gftest::Enc enc : {gftest::Enc::ascii, gftest::Enc::binary_le, gftest::Enc::binary_be}) {
    gftest::GenStyle style;
    style.enc = enc;
    const std::string path = tmp.file(std::string("a_") + gftest::format_name(enc) + ".ply");
    gftest::write_bytes(path, gftest::make_ply({cam, v, f}, style));
    read.push_back(gravifix::read_ply(path));
  }
  const IndexedMesh& m = read[1].mesh;
  REQUIRE(m.attributes.properties.size() == 5);
  const char* names[5] = {"nx", "confidence", "segment", "label", "id"};
  const PlyScalar types[5] = {PlyScalar::float32, PlyScalar::float64, PlyScalar::uint16, PlyScalar::int8, PlyScalar::int32};
  for (int p = 0; p < 5; ++p) {
    CHECK(m.attributes.properties[p].name == names[p]);
    CHECK(m.attributes.properties[p].type == types[p]);
  }
  CHECK(m.attributes.stride == 4 + 8 + 2 + 1 + 4);
  CHECK(value(m.attributes, 3, "confidence") == 1.0 / 3 + 3);
  CHECK(value(m.attributes, 2, "id") == -140000);
  // The polygon's two triangles both carry its value.
  REQUIRE(m.face_attributes.items() == 3);
  CHECK(value(m.face_attributes, 0, "facet") == -5);
  CHECK(value(m.face_attributes, 2, "facet") == 7);
  for (const auto& d : read) {
    CHECK(d.mesh.attributes.bytes == m.attributes.bytes);
    CHECK(d.mesh.face_attributes.bytes == m.face_attributes.bytes);
    REQUIRE(d.extra_elements.size() == 1);
    CHECK(d.extra_elements[0].bytes == read[1].extra_elements[0].bytes);
  }
  // Written and read again: the same names, types and bytes.
  const std::string back = tmp.file("back.ply");
  gravifix::WriteOptions wo;
  wo.extra_elements = &read[2].extra_elements;
  gravifix::write_ply(back, m, wo);
  const gravifix::PlyData again = gravifix::read_ply(back);
  CHECK(again.mesh.attributes.same_layout(m.attributes));
  CHECK(again.mesh.attributes.bytes == m.attributes.bytes);
  CHECK(again.mesh.face_attributes.bytes == m.face_attributes.bytes);
  REQUIRE(again.extra_elements.size() == 1);
  CHECK(again.extra_elements[0].bytes == read[1].extra_elements[0].bytes);
}

TEST_CASE("attributes: run keeps every input vertex's bytes in the clean mesh and every level", "[attributes]") {
  gftest::TempDir tmp;
  const IndexedMesh in = attributed_sample(30000, 5);
  const std::string input = write_scan(tmp, in);
  const gravifix::PlyData input_read = gravifix::read_ply(input);
  for (uint64_t cluster_faces : {uint64_t(0), uint64_t(2500)}) {
    INFO("clusters of " << cluster_faces << " faces");
    const std::string dir = tmp.file("out" + std::to_string(cluster_faces));
    fs::create_directories(dir);
    gravifix::RunOptions o;
    o.out_dir = dir;
    o.cluster_faces = cluster_faces;
    // With tiny clusters, targets well under the mesh leave a stitched mesh above the plan.
    o.targets = cluster_faces ? std::vector<uint64_t>{2000, 1000} : std::vector<uint64_t>{6000, 3000};
    o.min_vertices = 1000;
    const gravifix::RunResult r = gravifix::run_pipeline(input, o);
    if (cluster_faces) CHECK(r.clusters > 4);
    // Tiny clusters leave a stitched mesh larger than the plan: the pieces pass carries them too.
    if (cluster_faces) CHECK(r.log_text.find("simplify in pieces") != std::string::npos);
    const gravifix::PlyData clean = gravifix::read_ply(r.clean_path);
    CHECK(check_against_input(clean.mesh, in, r.clean_path) > 0);
    check_made_normals(clean.mesh);
    CHECK(element_bytes(clean, "camera") == element_bytes(input_read, "camera"));
    CHECK(element_bytes(clean, "range_grid") == element_bytes(input_read, "range_grid"));
    REQUIRE(r.level_paths.size() == 2);
    for (const std::string& path : r.level_paths) check_level(path, clean.mesh, in);
    // Face properties: kept on the faces that survived, 0 on made ones (filled) and changed ones.
    const std::size_t kept = check_face_values(clean.mesh, clean.mesh, nullptr, in, r.clean_path);
    CHECK(kept > clean.mesh.face_count() / 2);
    std::size_t filled_with_values = 0;
    for (std::size_t f = 0; f < clean.mesh.face_count(); ++f)
      filled_with_values += clean.mesh.face_flags[f] && value(clean.mesh.face_attributes, f, "facet") != 0;
    CHECK(filled_with_values == 0);
    for (const std::string& path : r.level_paths) {
      const gravifix::PlyData level = gravifix::read_ply(path);
      std::vector<int32_t> orig;
      level_orig_index(level, orig);
      const std::size_t level_kept = check_face_values(level.mesh, clean.mesh, &orig, in, path);
      CHECK(level_kept > 0);
      CHECK(level_kept < level.mesh.face_count());  // collapses re-pointed the others
    }
  }
}

namespace {

// Every `step`-th vertex's nx ny nz are the area-weighted normal of its mesh.
void check_own_normals(const std::string& path, std::size_t step) {
  INFO(path);
  const gravifix::PlyData d = gravifix::read_ply(path);
  REQUIRE(gravifix::normal_fields(d.mesh.attributes).present());
  const gravifix::NormalFields nf = gravifix::normal_fields(d.mesh.attributes);
  std::size_t off = 0, checked = 0;
  for (std::size_t v = 0; v < d.mesh.vertex_count(); v += step, ++checked) {
    const auto n = surface_normal(d.mesh, v);
    for (int c = 0; c < 3; ++c) off += std::abs(gravifix::get_value(d.mesh.attributes, d.mesh.attributes.of(v), nf.axis[c]) - n[c]) > 1e-5;
  }
  CHECK(checked > 10);
  CHECK(off == 0);
}

}  // namespace

TEST_CASE("attributes: run --recompute-normals writes the clean mesh's and each level's own", "[attributes]") {
  gftest::TempDir tmp;
  const std::string input = tmp.file("scan.ply");
  gravifix::write_ply(input, attributed_sample(20000, 3));
  IndexedMesh plain = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(20000));
  const std::string plain_input = tmp.file("plain.ply");  // no normals: they are added
  gravifix::write_ply(plain_input, plain);
  for (const std::string& in : {input, plain_input}) {
    const std::string dir = tmp.file(fs::path(in).stem().string() + "_out");
    fs::create_directories(dir);
    gravifix::RunOptions o;
    o.out_dir = dir;
    o.cluster_faces = 2500;
    o.targets = {5000};
    o.min_vertices = 1000;
    o.recompute_normals = true;
    const gravifix::RunResult r = gravifix::run_pipeline(in, o);
    check_own_normals(r.clean_path, 13);
    REQUIRE(r.level_paths.size() == 1);
    check_own_normals(r.level_paths[0], 7);
  }
}

TEST_CASE("attributes: clean and simplify keep them; --recompute-normals writes the surface's", "[attributes]") {
  gftest::TempDir tmp;
  const IndexedMesh in = attributed_sample(20000, 9);
  const std::string input = write_scan(tmp, in);
  const gravifix::PlyData input_read = gravifix::read_ply(input);
  const std::string bin = GRAVIFIX_BINARY;
  const std::string out = tmp.file("scan_clean.ply");
  REQUIRE(std::system((bin + " clean --quiet " + input + " -o " + out + " > /dev/null").c_str()) == 0);
  const gravifix::PlyData clean = gravifix::read_ply(out);
  CHECK(check_against_input(clean.mesh, in, out) > 0);
  check_made_normals(clean.mesh);
  CHECK(element_bytes(clean, "camera") == element_bytes(input_read, "camera"));
  CHECK(element_bytes(clean, "range_grid") == element_bytes(input_read, "range_grid"));
  // Faces from an input face keep its values (facet = input face + 1); made faces get 0.
  const PropertyBlock& fa = clean.mesh.face_attributes;
  REQUIRE(fa.items() == clean.mesh.face_count());
  std::size_t from_input = 0, bad = 0;
  for (std::size_t f = 0; f < clean.mesh.face_count(); ++f) {
    const double facet = value(fa, f, "facet");
    if (clean.mesh.face_flags[f]) {
      bad += facet != 0 || value(fa, f, "weight") != 0;
      continue;
    }
    const auto i = static_cast<std::size_t>(facet) - 1;
    bad += facet < 1 || i >= in.face_count() || std::memcmp(fa.of(f), in.face_attributes.of(i), fa.stride) != 0;
    ++from_input;
  }
  CHECK(bad == 0);
  CHECK(from_input > clean.mesh.face_count() / 2);

  const std::string levels = tmp.file("levels");
  REQUIRE(std::system((bin + " simplify " + out + " --targets 5000 --min-vertices 100 --out " + levels + " > /dev/null").c_str()) == 0);
  check_level(levels + "/scan_5K.ply", clean.mesh, in);

  // --recompute-normals: every vertex's normal is its mesh's, in the clean mesh and the level.
  const std::string rout = tmp.file("r_clean.ply"), rlevels = tmp.file("rlevels");
  REQUIRE(std::system((bin + " clean --quiet --recompute-normals " + input + " -o " + rout + " > /dev/null").c_str()) == 0);
  REQUIRE(std::system((bin + " simplify --recompute-normals " + rout + " --targets 5000 --min-vertices 100 --out " + rlevels +
                       " > /dev/null").c_str()) == 0);
  for (const std::string& path : {rout, rlevels + "/r_5K.ply"}) check_own_normals(path, 17);
}

TEST_CASE("attributes: recompute_normals gives unit area-weighted normals, adding nx ny nz when absent", "[attributes]") {
  IndexedMesh m;
  // A unit square in z = 0 and a fold up along x = 1: vertex 1 sees both planes.
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 1, 0, 1};
  m.triangles = {0, 1, 2, 0, 2, 3, 1, 4, 2};
  gravifix::add_normal_attributes(m);
  REQUIRE(gravifix::normal_fields(m.attributes).present());
  gravifix::recompute_normals(m);
  auto n = [&](std::size_t v, int c) { return gravifix::get_value(m.attributes, m.attributes.of(v), c); };
  CHECK(n(0, 2) == Approx(1));
  CHECK(n(3, 2) == Approx(1));
  // Vertex 1: the square's triangle (area 1/2, +z) and the fold's (area 1/2, normal -x... by winding).
  const double len = std::sqrt(n(1, 0) * n(1, 0) + n(1, 1) * n(1, 1) + n(1, 2) * n(1, 2));
  CHECK(len == Approx(1).epsilon(1e-6));
  CHECK(std::abs(n(1, 0)) == Approx(std::sqrt(0.5)).epsilon(1e-6));
  CHECK(n(1, 2) == Approx(std::sqrt(0.5)).epsilon(1e-6));
}

TEST_CASE("attributes: run's plan counts their bytes per vertex", "[attributes]") {
  gftest::TempDir tmp;
  IndexedMesh plain = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(20000));
  IndexedMesh attributed = plain;
  for (const auto& [name, type] : kSampleProperties) attributed.attributes.add(name, type);
  attributed.attributes.bytes.assign(attributed.vertex_count() * attributed.attributes.stride, 0);
  // The planned cluster size of the map line (budget 256M: above the 100K-face floor).
  auto planned = [&](const IndexedMesh& m, const std::string& name, std::string& attribute_bytes) {
    const std::string input = tmp.file(name + ".ply"), dir = tmp.file(name + "_out");
    gravifix::write_ply(input, m);
    fs::create_directories(dir);
    gravifix::RunOptions o;
    o.out_dir = dir;
    o.memory_budget = uint64_t(256) << 20;
    o.targets = {};
    gravifix::run_pipeline(input, o);
    const std::string log = gftest::read_bytes(dir + "/" + name + ".log.jsonl");
    auto field = [&](const std::string& key) {
      const std::size_t at = log.find("\"" + key + "\": ");
      if (at == std::string::npos) return std::string();
      const std::size_t from = at + key.size() + 4;
      return log.substr(from, log.find_first_of(",}", from) - from);
    };
    attribute_bytes = field("vertex_attribute_bytes");
    return std::stoull(field("cluster_faces"));
  };
  std::string plain_bytes, attributed_bytes;
  const uint64_t plain_faces = planned(plain, "plain", plain_bytes);
  const uint64_t attributed_faces = planned(attributed, "attributed", attributed_bytes);
  CHECK(plain_bytes.empty());                                // no field when there are none
  CHECK(attributed_bytes == std::to_string(4 * 3 + 4 + 8 + 1 + 4 + 4 + 4 + 1));  // + input_index, created
  // 0.6 x (budget - 8 B per vertex) / (2 x (300 + bytes)) faces per cluster.
  const double for_clusters = 0.6 * double((uint64_t(256) << 20) - 8 * plain.vertex_count());
  CHECK(plain_faces == uint64_t(for_clusters / (2 * 300)));
  CHECK(attributed_faces == uint64_t(for_clusters / (2 * (300 + 38))));
}

TEST_CASE("attributes: run writes the same clean mesh from an ascii, little- or big-endian input", "[attributes]") {
  using gftest::GenElement;
  GenElement v{"vertex",
               {{"x", "float", ""}, {"y", "float", ""}, {"z", "float", ""}, {"nx", "float", ""}, {"ny", "float", ""},
                {"nz", "float", ""}, {"confidence", "double", ""}, {"segment", "ushort", ""}},
               {}};
  const int n = 30;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      v.records.push_back({{0.5 * i}, {0.5 * j}, {0.25 * ((i * 7 + j * 3) % 5)}, {0}, {0.5}, {0.75}, {1.0 / (1 + i + j)},
                           {double(1000 + i + n * j)}});
  // Face properties around the corner list; one cell in four a quad (fanned into the same two
  // triangles, which both get its values).
  GenElement f{"face", {{"region", "short", ""}, {"vertex_indices", "int", "uchar"}, {"weight", "double", ""}}, {}};
  std::vector<std::vector<std::array<uint32_t, 3>>> record_triangles;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t a = i + n * j, b = a + 1, c = a + n, d = c + 1;
      auto add = [&](std::vector<double> corners, std::vector<std::array<uint32_t, 3>> tris) {
        const double r = double(f.records.size());
        f.records.push_back({{r - 700}, corners, {0.5 * r}});
        for (auto& t : tris) std::sort(t.begin(), t.end());
        record_triangles.push_back(tris);
      };
      if ((i + j) % 4 == 0) {
        add({double(a), double(b), double(d), double(c)}, {{a, b, d}, {a, d, c}});
      } else {
        add({double(a), double(b), double(d)}, {{a, b, d}});
        add({double(a), double(d), double(c)}, {{a, d, c}});
      }
    }
  GenElement cam{"camera", {{"focal", "float", ""}, {"k1", "double", ""}}, {{{0.5}, {-1e-3}}}};
  gftest::TempDir tmp;
  std::vector<std::string> written;
  for (gftest::Enc enc : {gftest::Enc::ascii, gftest::Enc::binary_le, gftest::Enc::binary_be}) {
    const std::string dir = tmp.file(gftest::format_name(enc));
    fs::create_directories(dir);
    gftest::GenStyle style;
    style.enc = enc;
    const std::string input = dir + "/grid.ply";
    gftest::write_bytes(input, gftest::make_ply({v, f, cam}, style));
    gravifix::RunOptions o;
    o.out_dir = dir;
    o.cluster_faces = 300;
    o.targets = {};
    written.push_back(gftest::read_bytes(gravifix::run_pipeline(input, o).clean_path));
  }
  CHECK(written[0] == written[1]);
  CHECK(written[2] == written[1]);
  const gravifix::PlyData d = gravifix::read_ply(tmp.file("binary_big_endian/grid_clean.ply"));
  REQUIRE(d.mesh.vertex_count() == std::size_t(n * n));
  for (std::size_t k = 0; k < d.mesh.vertex_count(); ++k) {
    const auto i = static_cast<std::size_t>(value(d.mesh.attributes, k, "input_index"));
    CHECK(value(d.mesh.attributes, k, "segment") == 1000 + i);
    CHECK(value(d.mesh.attributes, k, "confidence") == 1.0 / double(1 + i % n + i / n));
  }
  REQUIRE(d.extra_elements.size() == 1);
  CHECK(d.extra_elements[0].element.name == "camera");
  // Every face is an input face here (nothing to clean): each has its record's values, and its
  // corners are a triangle of that record.
  REQUIRE(d.mesh.face_attributes.items() == d.mesh.face_count());
  REQUIRE(d.mesh.face_count() == 2 * (n - 1) * (n - 1));
  std::size_t wrong = 0;
  for (std::size_t k = 0; k < d.mesh.face_count(); ++k) {
    const double region = value(d.mesh.face_attributes, k, "region");
    const auto r = static_cast<std::size_t>(region + 700);
    if (r >= record_triangles.size() || value(d.mesh.face_attributes, k, "weight") != 0.5 * double(r)) {
      ++wrong;
      continue;
    }
    std::array<uint32_t, 3> t;
    for (int c = 0; c < 3; ++c)
      t[c] = static_cast<uint32_t>(value(d.mesh.attributes, d.mesh.triangles[3 * k + c], "input_index"));
    std::sort(t.begin(), t.end());
    wrong += std::find(record_triangles[r].begin(), record_triangles[r].end(), t) == record_triangles[r].end();
  }
  CHECK(wrong == 0);
}

TEST_CASE("attributes: an extra element without records is copied as an empty element", "[attributes]") {
  // Found by the reader's fuzz harness: its empty bytes reached the writer as a null pointer.
  gftest::TempDir tmp;
  const std::string path = tmp.file("empty.ply"), back = tmp.file("back.ply");
  gftest::GenStyle style;
  style.enc = gftest::Enc::binary_be;
  auto elements = gftest::simple_mesh_elements({0, 0, 0, 1, 0, 0, 0, 1, 0}, {{0, 1, 2}});
  elements.push_back({"camera", {{"focal", "float", ""}}, {}});
  gftest::write_bytes(path, gftest::make_ply(elements, style));
  const gravifix::PlyData d = gravifix::read_ply(path);
  REQUIRE(d.extra_elements.size() == 1);
  CHECK(d.extra_elements[0].bytes.empty());
  gravifix::WriteOptions wo;
  wo.extra_elements = &d.extra_elements;
  gravifix::write_ply(back, d.mesh, wo);
  const gravifix::PlyData again = gravifix::read_ply(back);
  REQUIRE(again.extra_elements.size() == 1);
  CHECK(again.extra_elements[0].element.name == "camera");
  CHECK(again.extra_elements[0].element.count == 0);
}
