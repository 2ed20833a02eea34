// The public API (include/gravifix) as a consumer sees it: only <gravifix/gravifix.hpp> and
// libgravifix.so, nothing of src/. The CLI is used to make samples and as the reference the
// library's results must equal.
#include <gravifix/gravifix.hpp>

#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>

namespace fs = std::filesystem;
namespace gfx = gravifix::api;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("gravifix_api_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

void gravifix_cli(const std::string& args) {
  const std::string cmd = std::string(GRAVIFIX_BINARY) + " " + args + " >/dev/null 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
}

// A flat n x n grid of squares in the z = 0 plane, two triangles each.
gfx::Mesh grid(uint32_t n) {
  gfx::Mesh m;
  for (uint32_t y = 0; y <= n; ++y)
    for (uint32_t x = 0; x <= n; ++x) m.positions.insert(m.positions.end(), {double(x), double(y), 0.0});
  for (uint32_t y = 0; y < n; ++y)
    for (uint32_t x = 0; x < n; ++x) {
      const uint32_t a = y * (n + 1) + x, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.insert(m.triangles.end(), {a, b, d, a, d, c});
    }
  return m;
}

}  // namespace

TEST_CASE("api: write then read gives the same arrays", "[api]") {
  TempDir dir;
  gfx::Mesh m = grid(8);
  m.colors.assign(4 * m.vertex_count(), 0);
  for (std::size_t i = 0; i < m.colors.size(); ++i) m.colors[i] = static_cast<uint8_t>(i * 7);
  const std::vector<uint32_t> orig(m.vertex_count(), 3);
  gfx::write_ply(dir / "g.ply", m, &orig);
  gfx::ReadReport report;
  const gfx::Mesh back = gfx::read_ply(dir / "g.ply", &report);
  CHECK(back.positions == m.positions);
  CHECK(back.triangles == m.triangles);
  CHECK(back.colors == m.colors);
  CHECK(report.invalid_faces == 0);
  // Nothing left under a temporary name.
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);
}

namespace {

// `m` with quality, vertex properties (normals, a double and a ushort field) and face properties
// (a short before nothing else, a float): each value names its item, so a record shows where it
// came from.
void add_properties(gfx::Mesh& m) {
  const std::size_t nv = m.vertex_count(), nf = m.face_count();
  gfx::PropertyBlock& v = m.vertex_properties;
  v.add("nx", gfx::ScalarType::float32);
  v.add("ny", gfx::ScalarType::float32);
  v.add("nz", gfx::ScalarType::float32);
  v.add("confidence", gfx::ScalarType::float64);
  v.add("segment", gfx::ScalarType::uint16);
  v.bytes.resize(nv * v.stride);
  for (std::size_t i = 0; i < nv; ++i) {
    v.set(i, 0, 0.0), v.set(i, 1, 0.0), v.set(i, 2, 1.0);
    v.set(i, 3, 1.0 / double(i + 1));
    v.set(i, 4, double(i + 7));
    m.quality.push_back(float(i) * 0.5f);
  }
  gfx::PropertyBlock& f = m.face_properties;
  f.add("region", gfx::ScalarType::int16);
  f.add("weight", gfx::ScalarType::float32);
  f.bytes.resize(nf * f.stride);
  for (std::size_t i = 0; i < nf; ++i) f.set(i, 0, double(i) - 300), f.set(i, 1, 0.25 * double(i + 1));
}

bool same_layout(const gfx::PropertyBlock& a, const gfx::PropertyBlock& b) {
  if (a.properties.size() != b.properties.size() || a.stride != b.stride) return false;
  for (std::size_t p = 0; p < a.properties.size(); ++p)
    if (a.properties[p].name != b.properties[p].name || a.properties[p].type != b.properties[p].type ||
        a.properties[p].offset != b.properties[p].offset)
      return false;
  return true;
}

// Face f of `out` (corners in input vertex ids `orig`) has 0s, or the record of the input face
// with the same corners. Returns the faces that kept a record; counts the wrong ones in `bad`.
std::size_t kept_face_records(const gfx::Mesh& out, const std::vector<uint32_t>& orig, const gfx::Mesh& in,
                              std::size_t& bad) {
  std::size_t kept = 0;
  const gfx::PropertyBlock& fo = out.face_properties;
  for (std::size_t f = 0; f < out.face_count(); ++f) {
    const double weight = fo.get(f, 1);
    if (weight == 0) {
      bad += fo.get(f, 0) != 0;
      continue;
    }
    const auto i = static_cast<std::size_t>(std::lround(weight / 0.25)) - 1;
    std::multiset<uint32_t> a, b;
    for (int k = 0; k < 3; ++k) a.insert(orig[out.triangles[3 * f + k]]), b.insert(in.triangles[3 * i + k]);
    bad += i >= in.face_count() || a != b ||
           !std::equal(fo.bytes.begin() + f * fo.stride, fo.bytes.begin() + (f + 1) * fo.stride,
                       in.face_properties.bytes.begin() + i * fo.stride);
    ++kept;
  }
  return kept;
}

}  // namespace

TEST_CASE("api: vertex and face properties go in and out: files, clean, simplify", "[api][attributes]") {
  TempDir dir;
  gfx::Mesh m = grid(40);
  // A bump, so simplification has an error to order its collapses by.
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    const double x = m.positions[3 * v] - 20, y = m.positions[3 * v + 1] - 20;
    m.positions[3 * v + 2] = 8 * std::exp(-(x * x + y * y) / 60);
  }
  add_properties(m);
  gfx::write_ply(dir / "p.ply", m);
  const gfx::Mesh back = gfx::read_ply(dir / "p.ply");
  CHECK(back.quality == m.quality);
  CHECK(same_layout(back.vertex_properties, m.vertex_properties));
  CHECK(back.vertex_properties.bytes == m.vertex_properties.bytes);
  CHECK(same_layout(back.face_properties, m.face_properties));
  CHECK(back.face_properties.bytes == m.face_properties.bytes);

  // clean: each vertex keeps its input vertex's record (nothing to repair on a grid).
  const gfx::CleanResult c = gfx::clean(m);
  REQUIRE(same_layout(c.mesh.vertex_properties, m.vertex_properties));
  const gfx::PropertyBlock& cv = c.mesh.vertex_properties;
  std::size_t wrong = 0;
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    const uint32_t o = c.original_vertex[v];
    wrong += o >= m.vertex_count() ||
             !std::equal(cv.bytes.begin() + v * cv.stride, cv.bytes.begin() + (v + 1) * cv.stride,
                         m.vertex_properties.bytes.begin() + o * cv.stride) ||
             c.mesh.quality[v] != m.quality[o];
  }
  CHECK(wrong == 0);
  std::size_t bad = 0;
  CHECK(kept_face_records(c.mesh, c.original_vertex, m, bad) == m.face_count());
  CHECK(bad == 0);

  // simplify: a level vertex is an input vertex, with its record; a face keeps its record while
  // its corners are its input face's, and has 0s once a collapse re-pointed it.
  gfx::SimplifyOptions so;
  so.targets = {400};
  so.measure_error = false;
  const std::vector<gfx::Level> levels = gfx::simplify(m, so);
  REQUIRE(levels.size() == 1);
  const gfx::Mesh& l = levels[0].mesh;
  REQUIRE(same_layout(l.vertex_properties, m.vertex_properties));
  REQUIRE(same_layout(l.face_properties, m.face_properties));
  wrong = 0;
  for (std::size_t v = 0; v < l.vertex_count(); ++v) {
    const uint32_t o = levels[0].orig_index[v];
    const gfx::PropertyBlock& lv = l.vertex_properties;
    wrong += !std::equal(lv.bytes.begin() + v * lv.stride, lv.bytes.begin() + (v + 1) * lv.stride,
                         m.vertex_properties.bytes.begin() + o * lv.stride);
  }
  CHECK(wrong == 0);
  const std::size_t kept = kept_face_records(l, levels[0].orig_index, m, bad);
  CHECK(bad == 0);
  CHECK(kept > 0);
  CHECK(kept < l.face_count());

  // A level written with orig_index and read back: orig_index is one vertex property among them.
  gfx::write_ply(dir / "l.ply", l, &levels[0].orig_index);
  const gfx::Mesh lb = gfx::read_ply(dir / "l.ply");
  const int oi = lb.vertex_properties.find("orig_index");
  REQUIRE(oi == int(m.vertex_properties.properties.size()));
  CHECK(lb.vertex_properties.get(7, oi) == double(levels[0].orig_index[7]));
  gfx::write_ply(dir / "l2.ply", lb, &levels[0].orig_index);  // replaced, not written twice
  CHECK(gfx::read_ply(dir / "l2.ply").vertex_properties.stride == lb.vertex_properties.stride);
}

TEST_CASE("api: a property block that does not fit its mesh is refused", "[api][attributes]") {
  TempDir dir;
  auto refused = [&](const gfx::Mesh& m, const std::string& words) {
    try {
      gfx::write_ply(dir / "x.ply", m);
      FAIL("no error: " << words);
    } catch (const std::invalid_argument& e) {
      CHECK_THAT(e.what(), Catch::Matchers::Contains(words));
    }
    CHECK(!fs::exists(dir / "x.ply"));
  };
  gfx::Mesh m = grid(2);
  add_properties(m);
  gfx::Mesh short_bytes = m;
  short_bytes.vertex_properties.bytes.pop_back();
  refused(short_bytes, "vertex_properties: holds");
  gfx::Mesh twice = m;
  twice.face_properties.add("region", gfx::ScalarType::int8);
  twice.face_properties.bytes.assign(twice.face_count() * twice.face_properties.stride, 0);
  refused(twice, "region appears twice");
  gfx::Mesh own = m;
  own.vertex_properties.properties[3].name = "quality";
  refused(own, "quality is written from the mesh's own field");
  gfx::Mesh moved = m;
  moved.vertex_properties.properties[1].offset = 2;
  refused(moved, "ny is at offset 2, not 4");
  gfx::Mesh spaced = m;
  spaced.face_properties.properties[0].name = "my region";
  refused(spaced, "has a space");
  gfx::Mesh q = m;
  q.quality.pop_back();
  refused(q, "quality holds");
}

TEST_CASE("api: bad files and bad arrays throw the documented errors", "[api]") {
  TempDir dir;
  try {
    gfx::read_ply(dir / "missing.ply");
    FAIL("no error for a missing file");
  } catch (const gfx::IoError& e) {
    CHECK(std::string(e.what()).find("missing.ply") != std::string::npos);
  }
  std::ofstream(dir / "bad.ply") << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\nzz\n";
  try {
    gfx::read_ply(dir / "bad.ply");
    FAIL("no error for a malformed file");
  } catch (const gfx::PlyError& e) {
    CHECK(e.file() == dir / "bad.ply");
    CHECK(std::string(e.what()).find("bad.ply") != std::string::npos);
  }
  gfx::Mesh m = grid(2);
  m.triangles[4] = 99;
  CHECK_THROWS_AS(gfx::clean(m), std::invalid_argument);
  CHECK_THROWS_WITH(gfx::simplify(m), Catch::Contains("uses vertex 99"));
  gfx::Mesh nan = grid(2);
  nan.positions[4] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(gfx::simplify(nan), Catch::Contains("NaN"));
  gfx::Mesh ragged = grid(2);
  ragged.positions.pop_back();
  CHECK_THROWS_AS(gfx::diagnose(ragged), std::invalid_argument);
  CHECK_THROWS_AS(gfx::clean(gfx::Mesh{}), gfx::InputError);
  CHECK_THROWS_AS(gfx::compare(grid(2), gfx::Mesh{}), gfx::InputError);
}

TEST_CASE("api: diagnose, clean, simplify and compare on the sample equal the commands' results", "[api]") {
  TempDir dir;
  gravifix_cli("sample " + dir / "s.ply" + " --faces 40000");
  const gfx::Diagnosis d = gfx::diagnose(dir / "s.ply", {.intersections = true});
  CHECK(d.faces > 30000);
  CHECK(d.needs_cleaning);  // the sample carries a few defects
  CHECK(d.intersecting_pairs >= 0);

  std::vector<std::string> stages;
  std::string clean_log;
  const auto record = [&](const gfx::Progress& p) {
    stages.push_back(p.stage);
    if (p.stage == "clean" && !p.message.empty()) clean_log = p.message;
    return true;
  };
  gfx::CleanResult c = gfx::clean(gfx::read_ply(dir / "s.ply"), {}, record);
  CHECK(c.success);
  CHECK(c.remaining.empty());
  CHECK(c.status.rfind("GFX1", 0) == 0);
  CHECK(clean_log == c.log);
  CHECK(c.original_vertex.size() == c.mesh.vertex_count());
  const gfx::Diagnosis after = gfx::diagnose(c.mesh, {.intersections = true});
  CHECK(after.nonmanifold_edges == 0);
  CHECK(after.intersecting_pairs == 0);
  CHECK_FALSE(after.needs_cleaning);

  // The CLI's levels of the same clean mesh, from the file the library writes.
  gfx::write_ply(dir / "s_clean.ply", c.mesh);
  gravifix_cli("simplify " + dir / "s_clean.ply" + " --targets 8000,2000 --min-vertices 1");
  const gfx::Mesh clean_read = gfx::read_ply(dir / "s_clean.ply");
  stages.clear();
  const std::vector<gfx::Level> levels = gfx::simplify(clean_read, {.targets = {2000, 8000}}, record);
  REQUIRE(levels.size() == 2);
  CHECK(levels[0].name == "8K");
  CHECK(levels[1].name == "2K");
  CHECK(std::count(stages.begin(), stages.end(), "level") == 2);
  for (const gfx::Level& l : levels) {
    INFO(l.name);
    const gfx::Mesh cli = gfx::read_ply(dir / ("s_" + l.name + ".ply"));
    CHECK(cli.triangles == l.mesh.triangles);
    CHECK(cli.positions == l.mesh.positions);
    CHECK(cli.colors == l.mesh.colors);
    CHECK(l.clean);
    CHECK(l.max_error_percent > 0);
    REQUIRE(l.orig_index.size() == l.mesh.vertex_count());
    for (std::size_t v = 0; v < l.orig_index.size(); ++v)
      REQUIRE(std::equal(&l.mesh.positions[3 * v], &l.mesh.positions[3 * v + 3], &clean_read.positions[3 * l.orig_index[v]]));
  }
  // Nested: the coarse level's vertices are vertices of the fine one.
  const std::set<uint32_t> fine(levels[0].orig_index.begin(), levels[0].orig_index.end());
  for (uint32_t o : levels[1].orig_index) REQUIRE(fine.count(o));

  const gfx::Comparison same = gfx::compare(clean_read, clean_read);
  CHECK(same.a_to_b.max <= 1e-12 * same.diagonal_a);  // a few ulps at face centroids (docs/cli.md)
  const gfx::Comparison coarse = gfx::compare(clean_read, levels[1].mesh);
  CHECK(coarse.hausdorff_percent == Approx(levels[1].max_error_percent).epsilon(1e-9));
}

TEST_CASE("api: a callback that returns false cancels", "[api]") {
  const gfx::Mesh m = grid(40);
  int calls = 0;
  CHECK_THROWS_AS(gfx::simplify(m, {.targets = {100}}, [&](const gfx::Progress&) { return ++calls < 1; }),
                  gfx::Cancelled);
  CHECK(calls == 1);
}

TEST_CASE("api: run writes what the command writes, and a cancelled run leaves nothing", "[api]") {
  TempDir dir;
  gravifix_cli("sample " + dir / "s.ply" + " --faces 40000");
  std::set<std::string> stages;
  gfx::RunOptions o;
  o.targets = {5000};
  o.min_vertices = 1000;
  const gfx::RunResult r = gfx::run(dir / "s.ply", dir / "out", o, [&](const gfx::Progress& p) {
    stages.insert(p.stage);
    return true;
  });
  CHECK(r.clean_ok);
  CHECK(r.status.rfind("GFX1", 0) == 0);
  CHECK(fs::exists(r.clean_path));
  REQUIRE(r.level_paths.size() == 1);
  CHECK(fs::exists(r.level_paths[0]));
  CHECK(stages.count("clusters"));
  CHECK(stages.count("log"));

  // Cancelled before anything is written: nothing at all is left; later: no temporary file.
  for (const std::string stage : {"map", "clusters", "simplify"}) {
    INFO(stage);
    const fs::path out = dir.path / ("cancel_" + stage);
    bool seen = false;
    CHECK_THROWS_AS(gfx::run(dir / "s.ply", out.string(), o, [&](const gfx::Progress& p) {
                      seen = seen || p.stage == stage;
                      return !seen;
                    }),
                    gfx::Cancelled);
    CHECK(seen);
    std::vector<std::string> left;
    if (fs::exists(out))
      for (const auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
    if (stage == "simplify") {
      CHECK(left == std::vector<std::string>{"s_clean.ply"});
    } else {
      CHECK(left.empty());
    }
  }
}

TEST_CASE("api: version", "[api]") {
  CHECK(gfx::version().find('.') != std::string::npos);
  CHECK_FALSE(gfx::git_revision().empty());
}
