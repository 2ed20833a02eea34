// The renderer: exact silhouettes of a known scene, heat maps, determinism across thread counts.
#include <tbb/global_control.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "sample/scan_sample.hpp"
#include "report/colour_map.hpp"
#include "report/mesh_marks.hpp"
#include "report/streamed_distance.hpp"
#include "stream/ply_writer.hpp"
#include "report/heat_map.hpp"
#include "report/png_file.hpp"
#include "report/render.hpp"
#include "report/views.hpp"

using namespace gravifix;
using namespace gravifix::report;

namespace {

// The unit cube [0,1]^3, 12 triangles wound outwards.
IndexedMesh unit_cube() {
  IndexedMesh m;
  for (int i = 0; i < 8; ++i) m.positions.insert(m.positions.end(), {double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  m.triangles = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  return m;
}

// Looking down -z at the plane z = 2, centred on (cx, cy), `half` wide, square picture.
View top_view(double cx, double cy, double half) {
  View v;
  v.name = "top";
  v.center = {cx, cy, 2};
  v.direction = {0, 0, -1};
  v.right = {1, 0, 0};
  v.up = {0, 1, 0};
  v.light = {0, 0, 1};
  v.half_width = v.half_height = half;
  return v;
}

std::size_t count_hits(const Hits& h) {
  return std::size_t(std::count_if(h.face.begin(), h.face.end(), [](uint32_t f) { return f != kNoHit; }));
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("a unit cube seen along an axis covers exactly its square of pixels", "[render]") {
  const IndexedMesh cube = unit_cube();
  RenderScene scene(cube);
  // 100 x 100 pixels over [-0.5, 1.5]^2: a pixel is 0.02 wide, its centres never on the cube's
  // edges, so the square [0, 1]^2 holds exactly 50 x 50 pixel centres.
  const Hits h = scene.trace(top_view(0.5, 0.5, 1.0), 100, 100);
  CHECK(count_hits(h) == 2500);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) {
      const bool inside = x >= 25 && x < 75 && y >= 25 && y < 75;
      REQUIRE((h.face[std::size_t(y) * 100 + std::size_t(x)] != kNoHit) == inside);
    }
  // Every hit is on the top face (z = 1: faces 2 and 3), one unit below the camera plane.
  for (std::size_t i = 0; i < h.pixels(); ++i)
    if (h.face[i] != kNoHit) {
      REQUIRE((h.face[i] == 2 || h.face[i] == 3));
      REQUIRE(h.depth[i] == Approx(1.0).margin(1e-6));
    }
  // Shifted by a quarter of the picture: 25 columns leave it.
  const Hits shifted = scene.trace(top_view(1.0, 0.5, 1.0), 100, 100);
  CHECK(count_hits(shifted) == 2500);
  CHECK(shifted.face[50 * 100 + 0] != kNoHit);
  CHECK(shifted.face[50 * 100 + 50] == kNoHit);
  // A wide picture (200 x 100 over [-1.5, 2.5] x [-0.5, 1.5]): the same square of 50 x 50.
  View wide = top_view(0.5, 0.5, 2.0);
  wide.half_height = 1.0;
  CHECK(count_hits(scene.trace(wide, 200, 100)) == 2500);
}

TEST_CASE("every hit's face and barycentrics give a point on the pixel's ray, in any face order", "[render]") {
  // The scene pairs consecutive faces into quads: the face and the corner weights it reports
  // must be the face's own, whichever triangle of a quad the ray met, and faces alone too.
  ScanSampleOptions so;
  so.rows = 30;
  so.cols = 50;
  IndexedMesh sherd = make_scan_sample(so);
  const bool shuffled = GENERATE(false, true);
  if (shuffled) {  // no two consecutive faces share an edge any more: every face alone
    const std::size_t nf = sherd.face_count();
    std::vector<uint32_t> t(sherd.triangles.size());
    for (std::size_t f = 0; f < nf; ++f) {
      const std::size_t g = (f * 7919) % nf;
      // corners rotated too, so the weights' mapping is checked for every corner order
      for (int k = 0; k < 3; ++k) t[3 * f + std::size_t(k)] = sherd.triangles[3 * g + std::size_t((k + f) % 3)];
    }
    sherd.triangles = t;
  }
  RenderScene scene(sherd);
  for (const View& v : principal_views(sherd, 160, 120)) {
    const Hits h = scene.trace(v, 160, 120);
    REQUIRE(count_hits(h) > 2000);
    std::vector<uint32_t> pixel_of;
    const std::vector<double> p = hit_points(h, sherd, &pixel_of);
    const double px = 2 * v.half_width / 160, py = 2 * v.half_height / 120;
    for (std::size_t k = 0; k < pixel_of.size(); ++k) {
      const std::size_t i = pixel_of[k];
      INFO("pixel " << i << " face " << h.face[i] << " u " << h.u[i] << " v " << h.v[i]);
      REQUIRE(h.u[i] >= -1e-5f);
      REQUIRE(h.v[i] >= -1e-5f);
      REQUIRE(h.u[i] + h.v[i] <= 1 + 1e-5f);
      const double d[3] = {p[3 * k] - v.center[0], p[3 * k + 1] - v.center[1], p[3 * k + 2] - v.center[2]};
      const double sx = d[0] * v.right[0] + d[1] * v.right[1] + d[2] * v.right[2];
      const double sy = d[0] * v.up[0] + d[1] * v.up[1] + d[2] * v.up[2];
      const double x = (sx + v.half_width) / px - 0.5, y = (v.half_height - sy) / py - 0.5;
      REQUIRE(std::abs(x - double(i % 160)) < 1e-3);
      REQUIRE(std::abs(y - double(i / 160)) < 1e-3);
    }
  }
}

TEST_CASE("shading: a face towards the light is brighter than one at a slant; background stays", "[render]") {
  const IndexedMesh cube = unit_cube();
  RenderScene scene(cube);
  View v = top_view(0.5, 0.5, 1.0);
  const Hits h = scene.trace(v, 100, 100);
  Paint p;
  p.base = {200, 100, 50};
  p.ambient = 0.25;
  const Image lit = shade(h, cube, v, p);
  CHECK(lit.at(50, 50) == Rgb{200, 100, 50});  // light along the normal: full Lambert
  CHECK(lit.at(0, 0) == p.background);
  v.light = {1, 0, 0};  // grazing: ambient only
  const Image dark = shade(h, cube, v, p);
  CHECK(dark.at(50, 50) == Rgb{50, 25, 13});
}

TEST_CASE("face classes paint faces with their palette colour", "[render]") {
  const IndexedMesh cube = unit_cube();
  RenderScene scene(cube);
  const View v = top_view(0.5, 0.5, 1.0);
  const Hits h = scene.trace(v, 100, 100);
  std::vector<uint8_t> cls(cube.face_count(), 0);
  cls[2] = 1;  // one of the two top triangles
  Paint p;
  p.face_class = &cls;
  p.palette = {Rgb{255, 0, 0}};
  const Image img = shade(h, cube, v, p);
  std::size_t red = 0, base = 0;
  for (std::size_t i = 0; i < h.pixels(); ++i) {
    if (h.face[i] == kNoHit) continue;
    const Rgb c = img.at(int(i % 100), int(i / 100));
    red += c == Rgb{255, 0, 0};
    base += c == p.base;
    REQUIRE((c == Rgb{255, 0, 0}) == (h.face[i] == 2));
  }
  CHECK(red > 1000);
  CHECK(red + base == 2500);
}

TEST_CASE("edges are drawn where they are seen and hidden behind the surface", "[render]") {
  const IndexedMesh cube = unit_cube();
  RenderScene scene(cube);
  const View v = top_view(0.5, 0.5, 1.0);
  const Hits h = scene.trace(v, 100, 100);
  Paint p;
  const Image plain = shade(h, cube, v, p);
  Image top = plain, bottom = plain;
  // The diagonals of the top face (seen) and of the bottom face (behind it), which cross the
  // picture's inside, away from the outline where both sides would show.
  draw_edges(top, h, v, cube, {{5, 6}}, Rgb{0, 0, 255});
  draw_edges(bottom, h, v, cube, {{1, 2}}, Rgb{0, 0, 255});
  std::size_t blue_top = 0, changed_bottom = 0;
  for (int y = 30; y < 70; ++y)
    for (int x = 30; x < 70; ++x) {
      blue_top += top.at(x, y) == Rgb{0, 0, 255};
      changed_bottom += !(bottom.at(x, y) == plain.at(x, y));
    }
  CHECK(blue_top >= 40);
  CHECK(changed_bottom == 0);
}

TEST_CASE("viridis is its authors' 256-entry table, its lightness rising end to end", "[render]") {
  // Entries as matplotlib's viridis gives them at 0, 1/4, 1/2, 3/4 and 1 (#440154 ... #fde725).
  CHECK(hex(viridis_entry(0)) == "#440154");
  CHECK(hex(viridis_entry(64)) == "#3b528b");
  CHECK(hex(viridis_entry(128)) == "#21918c");
  CHECK(hex(viridis_entry(192)) == "#5ec962");
  CHECK(hex(viridis_entry(255)) == "#fde725");
  CHECK(viridis(0.5) == viridis_entry(128));
  CHECK(viridis(-1) == viridis_entry(0));
  CHECK(viridis(std::nan("")) == viridis_entry(0));
  CHECK(viridis(2) == viridis_entry(255));
  // CIE L* of each entry: from about 15 to 91, no step down beyond the 8-bit rounding (0.05).
  auto lightness = [](Rgb c) {
    auto lin = [](uint8_t v) {
      const double x = v / 255.0;
      return x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4);
    };
    const double y = 0.2126 * lin(c.r) + 0.7152 * lin(c.g) + 0.0722 * lin(c.b);
    return y > 0.008856 ? 116 * std::cbrt(y) - 16 : 903.3 * y;
  };
  double previous = lightness(viridis_entry(0));
  CHECK(previous == Approx(14.9).margin(0.1));
  for (int i = 1; i < 256; ++i) {
    const double l = lightness(viridis_entry(i));
    CHECK(l > previous - 0.05);
    CHECK(l < previous + 0.7);
    previous = l;
  }
  CHECK(previous == Approx(90.9).margin(0.1));
}

TEST_CASE("a heat map of a mesh against itself is uniformly the colour of 0", "[render]") {
  ScanSampleOptions so;
  so.rows = 40;
  so.cols = 80;
  const IndexedMesh sherd = make_scan_sample(so);
  RenderScene scene(sherd);
  SurfaceIndex self(sherd);
  const double diagonal = surface_diagonal(sherd);
  for (const View& v : principal_views(sherd, 320, 240)) {
    const Hits h = scene.trace(v, 320, 240);
    const PixelDistances d = pixel_distances(h, sherd, self);
    REQUIRE(count_hits(h) > 1000);
    CHECK(d.max < kHeatFloorOfDiagonal * diagonal);
    const Image img = heat_picture(h, sherd, v, d, heat_scale(d.max, diagonal));
    // Every hit pixel has viridis(0) shaded, nothing else: same hue, so each channel is the
    // colour of 0 times one light factor.
    Paint p;
    p.base = viridis(0);
    p.vertex_colours = false;
    p.ambient = kHeatAmbient;
    const Image expected = shade(h, sherd, v, p);
    CHECK((img.rgb == expected.rgb));
  }
}

TEST_CASE("a heat map shows a shifted copy's offset and marks its maximum", "[render]") {
  IndexedMesh plate;
  for (int j = 0; j <= 10; ++j)
    for (int i = 0; i <= 10; ++i) plate.positions.insert(plate.positions.end(), {i * 0.1, j * 0.1, 0.0});
  for (uint32_t j = 0; j < 10; ++j)
    for (uint32_t i = 0; i < 10; ++i) {
      const uint32_t a = j * 11 + i;
      plate.triangles.insert(plate.triangles.end(), {a, a + 1, a + 12, a, a + 12, a + 11});
    }
  IndexedMesh lifted = plate;
  for (std::size_t v = 0; v < lifted.vertex_count(); ++v) lifted.positions[3 * v + 2] = 0.01 * lifted.positions[3 * v];
  SurfaceIndex ref(plate);
  RenderScene scene(lifted);
  const View v = top_view(0.5, 0.5, 0.6);
  const Hits h = scene.trace(v, 120, 120);
  const PixelDistances d = pixel_distances(h, lifted, ref);
  CHECK(d.max == Approx(0.01).margin(2e-4));  // the lifted edge x = 1 is 0.01 above the plate
  CHECK(d.max_x > 100);                        // and on the right of the picture
  const Image img = heat_picture(h, lifted, v, d, heat_scale(d.max, std::sqrt(2.0)));
  CHECK(img.at(d.max_x + 9, d.max_y) == Rgb{255, 40, 40});  // the marker's ring
}

TEST_CASE("renders are byte-identical PNGs for any thread count", "[render]") {
  ScanSampleOptions so;
  so.rows = 80;
  so.cols = 160;
  const IndexedMesh sherd = make_scan_sample(so);
  const auto dir = std::filesystem::temp_directory_path() / "gravifix_test_render";
  std::filesystem::create_directories(dir);
  std::vector<std::string> bytes;
  for (int threads : {1, 2, 3}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    RenderScene scene(sherd);
    std::string all;
    for (const View& v : principal_views(sherd, 400, 300)) {
      const Hits h = scene.trace(v, 400, 300);
      const std::string path = (dir / ("t" + std::to_string(threads) + v.name + ".png")).string();
      write_png(path, shade(h, sherd, v, Paint{}));
      all += file_bytes(path);
      // The PNG holds the picture exactly.
      CHECK((read_png(path).rgb == shade(h, sherd, v, Paint{}).rgb));
    }
    bytes.push_back(all);
  }
  CHECK(bytes[0].size() > 3000);
  CHECK((bytes[0] == bytes[1]));
  CHECK((bytes[0] == bytes[2]));
  std::filesystem::remove_all(dir);
}

TEST_CASE("principal views look at a plate's faces and along its edge", "[render]") {
  IndexedMesh plate;  // 4 x 1 in x and y, in z = 0
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 16; ++i) plate.positions.insert(plate.positions.end(), {i * 0.25, j * 0.25, 0.0});
  for (uint32_t j = 0; j < 4; ++j)
    for (uint32_t i = 0; i < 16; ++i) {
      const uint32_t a = j * 17 + i;
      plate.triangles.insert(plate.triangles.end(), {a, a + 1, a + 18, a, a + 18, a + 17});
    }
  const std::vector<View> views = principal_views(plate, 400, 300);
  REQUIRE(views.size() == 3);
  CHECK(std::abs(views[0].direction[2]) == Approx(1));  // the faces: along z
  CHECK(std::abs(views[1].direction[2]) == Approx(1));
  CHECK(views[0].direction[2] == Approx(-views[1].direction[2]));
  CHECK(std::abs(views[2].direction[1]) == Approx(1));  // edge-on: along the plate's width
  CHECK(std::abs(views[0].right[0]) == Approx(1));      // its length across the picture
  RenderScene scene(plate);
  const Hits h = scene.trace(views[0], 400, 300);
  // 4 x 1 framed with a 5 % margin across 400 pixels: a pixel is 4.2 / 400 wide.
  const double pixel = 4 * 1.05 / 400;
  CHECK(double(count_hits(h)) == Approx((4 / pixel) * (1 / pixel)).epsilon(0.02));
}

TEST_CASE("defect faces and boundary edges of hand-made meshes", "[render]") {
  // Three triangles on the edge {0, 1} (a fin), and a fourth one alone with a repeated index.
  IndexedMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0, 0.5, 0, 1, 5, 5, 5};
  m.triangles = {0, 1, 2, 1, 0, 3, 0, 1, 4, 5, 5, 0};
  const DefectFaces d = find_defect_faces(m);
  CHECK(d.nonmanifold == 3);
  CHECK(d.degenerate == 1);
  CHECK(d.face_class == std::vector<uint8_t>{kNonManifold, kNonManifold, kNonManifold, kDegenerate});
  CHECK(class_edges(m, d.face_class, kDegenerate).size() == 3);
  // One triangle: its three edges are boundary; two sharing an edge: four.
  IndexedMesh t;
  t.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  t.triangles = {0, 1, 2};
  CHECK(boundary_edges(t).size() == 3);
  t.triangles = {0, 1, 2, 1, 3, 2};
  const auto rims = boundary_edges(t);
  CHECK(rims.size() == 4);
  CHECK(std::find(rims.begin(), rims.end(), std::pair<uint32_t, uint32_t>(1, 2)) == rims.end());
  CHECK(find_defect_faces(t).nonmanifold == 0);
  // Two triangles piercing each other.
  IndexedMesh x;
  x.positions = {0, 0, 0, 2, 0, 0, 0, 2, 0, 0.5, 0.5, -1, 0.5, 0.5, 1, 3, 3, 0};
  x.triangles = {0, 1, 2, 3, 4, 5};
  CHECK(find_defect_faces(x).intersecting == 2);
}

TEST_CASE("distances to a surface read in blocks equal those of the whole mesh", "[render]") {
  ScanSampleOptions so;
  so.rows = 30;
  so.cols = 60;
  const IndexedMesh sherd = make_scan_sample(so);
  const auto dir = std::filesystem::temp_directory_path() / "gravifix_test_streamed";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "sherd.ply").string();
  write_ply(path, sherd);
  // Points around the sherd: its vertices pushed out along a fixed direction by varying amounts.
  std::vector<double> pts;
  for (std::size_t v = 0; v < sherd.vertex_count(); v += 7)
    for (int k = 0; k < 3; ++k) pts.push_back(sherd.positions[3 * v + std::size_t(k)] + 0.01 * double(v % 13) * (k + 1));
  const std::vector<double> whole = SurfaceIndex(sherd).distances(pts);
  for (std::size_t block : {std::size_t(500), std::size_t(1) << 20}) {
    const FileDistances fd = distances_to_file_surface(path, pts, dir.string(), block);
    REQUIRE(fd.distance.size() == whole.size());
    for (std::size_t i = 0; i < whole.size(); ++i) REQUIRE(fd.distance[i] == whole[i]);
    CHECK(fd.diagonal == surface_diagonal(sherd));
  }
  // With a bound above each answer (twice it, plus a little), the same answers.
  std::vector<double> bound(whole.size());
  for (std::size_t i = 0; i < whole.size(); ++i) bound[i] = 2 * whole[i] + 1e-3;
  const FileDistances bounded = distances_to_file_surface(path, pts, dir.string(), 500, &bound);
  for (std::size_t i = 0; i < whole.size(); ++i) REQUIRE(bounded.distance[i] == whole[i]);
  std::filesystem::remove_all(dir);
}
