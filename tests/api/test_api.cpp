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
