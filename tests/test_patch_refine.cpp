// Tests for src/mesh/patch_refine (Liepa 2003, section 4: refinement of a hole patch). The patches
// come from triangulate_hole, as in the cleaning pipeline; the results are checked with local edge
// counts, exact predicates and plain geometry, never with the implementation's own structures.
#include <catch2/catch.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "mesh/exact_predicates.hpp"
#include "mesh/hole_fill.hpp"
#include "mesh/vec3.hpp"
#include "test_util.hpp"
#include "mesh/patch_refine.hpp"

using gravifix::HoleLoop;
using gravifix::kNoVertex;
using gravifix::PatchRefineOptions;
using gravifix::refine_patch;
using gravifix::RefinedPatch;
using gravifix::triangulate_hole;
using Tri = std::array<uint32_t, 3>;

namespace {

constexpr double kPi = std::numbers::pi;

using V3 = gravifix::Vec3;
using gravifix::cross;
using gravifix::dot;
using gravifix::norm;

uint64_t directed(uint32_t a, uint32_t b) { return (static_cast<uint64_t>(a) << 32) | b; }
uint64_t undirected(uint32_t a, uint32_t b) { return a < b ? directed(a, b) : directed(b, a); }

/// Positions as the flat xyz array refine_patch takes.
struct Points {
  std::vector<double> xyz;
  uint32_t add(double x, double y, double z = 0) {
    xyz.insert(xyz.end(), {x, y, z});
    return size() - 1;
  }
  uint32_t size() const { return static_cast<uint32_t>(xyz.size() / 3); }
  V3 at(uint32_t v) const { return {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]}; }
  const double* ptr(uint32_t v) const { return &xyz[3 * v]; }
  V3 normal(const Tri& t) const { return cross(at(t[1]) - at(t[0]), at(t[2]) - at(t[0])); }
  double area(const Tri& t) const { return 0.5 * norm(normal(t)); }
};

/// A hole: the loop (CCW seen from +z unless reversed), its scales and triangulate_hole's patch.
struct Hole {
  Points p;
  std::vector<uint32_t> loop;
  std::vector<double> scale;
  std::vector<Tri> patch;
};

/// Regular n-gon of the given radius in the plane z = 0 (or lifted to z = lift * sin(2 theta), a
/// saddle), every loop vertex with the same scale.
Hole polygon(uint32_t n, double radius, double scale, double lift = 0, bool reversed = false) {
  Hole h;
  for (uint32_t i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n * (reversed ? -1 : 1);
    h.loop.push_back(h.p.add(radius * std::cos(a), radius * std::sin(a), lift * std::sin(2 * a)));
  }
  h.scale.assign(n, scale);
  HoleLoop hl;  // members assigned one by one: HoleLoop may grow optional members
  hl.vertices = h.loop;
  hl.opposite.assign(n, kNoVertex);
  h.patch = triangulate_hole(h.p.xyz.data(), hl);
  return h;
}

/// The loop's positions followed by the refinement's new vertices (first_new_id = loop size).
Points with_new(const Hole& h, const RefinedPatch& r) {
  Points all = h.p;
  all.xyz.insert(all.xyz.end(), r.new_positions.begin(), r.new_positions.end());
  return all;
}

double total_area(const Points& p, const std::vector<Tri>& tris) {
  double a = 0;
  for (const Tri& t : tris) a += p.area(t);
  return a;
}

/// The structural contract: ids in range, every new vertex used, 2 more triangles per new vertex,
/// no repeated id or exactly collinear triangle, every loop edge present exactly once in its
/// original direction (the same directed edge as in the input patch) and never reversed, every
/// other edge shared by exactly two triangles in opposite directions.
void check_valid(const Hole& h, const RefinedPatch& r) {
  const Points all = with_new(h, r);
  const uint32_t num_new = static_cast<uint32_t>(r.new_positions.size() / 3);
  REQUIRE(r.new_positions.size() == 3 * num_new);
  REQUIRE(r.triangles.size() == h.patch.size() + 2 * num_new);
  std::map<uint64_t, int> half;
  std::set<uint32_t> used;
  for (const Tri& t : r.triangles) {
    for (int c = 0; c < 3; ++c) {
      REQUIRE(t[c] < all.size());
      used.insert(t[c]);
      ++half[directed(t[c], t[(c + 1) % 3])];
    }
    REQUIRE(t[0] != t[1]);
    REQUIRE(t[1] != t[2]);
    REQUIRE(t[0] != t[2]);
    CHECK_FALSE(gravifix::exact::collinear3d(all.ptr(t[0]), all.ptr(t[1]), all.ptr(t[2])));
  }
  for (uint32_t v = h.p.size(); v < all.size(); ++v) CHECK(used.count(v) == 1);
  std::set<uint64_t> loop_edges;
  for (std::size_t i = 0; i < h.loop.size(); ++i) {
    const uint32_t a = h.loop[i], b = h.loop[(i + 1) % h.loop.size()];
    loop_edges.insert(undirected(a, b));
    CHECK(half[directed(a, b)] == 1);
    CHECK(half.count(directed(b, a)) == 0);
  }
  for (const auto& [key, count] : half) {
    const uint32_t a = static_cast<uint32_t>(key >> 32), b = static_cast<uint32_t>(key);
    if (loop_edges.count(undirected(a, b))) continue;
    INFO("edge " << a << " -> " << b);
    CHECK(count == 1);
    CHECK(half.count(directed(b, a)) == 1);
  }
}

/// sin(alpha + beta) for the angles opposite every interior edge (alpha + beta > pi when negative),
/// scaled to unit edge vectors; the edges whose opposite corners are both loop vertices are left
/// out (refine_patch never creates a loop-loop edge by a flip).
double worst_delaunay(const Hole& h, const RefinedPatch& r) {
  const Points all = with_new(h, r);
  std::map<uint64_t, uint32_t> opposite;  // directed edge -> third corner
  for (const Tri& t : r.triangles)
    for (int c = 0; c < 3; ++c) opposite[directed(t[c], t[(c + 1) % 3])] = t[(c + 2) % 3];
  double worst = 1;
  for (const auto& [key, c] : opposite) {
    const uint32_t a = static_cast<uint32_t>(key >> 32), b = static_cast<uint32_t>(key);
    const auto twin = opposite.find(directed(b, a));
    if (a > b || twin == opposite.end()) continue;
    const uint32_t d = twin->second;
    if (c < h.p.size() && d < h.p.size()) continue;
    const V3 ca = all.at(a) - all.at(c), cb = all.at(b) - all.at(c);
    const V3 da = all.at(a) - all.at(d), db = all.at(b) - all.at(d);
    const double s = (dot(ca, cb) * norm(cross(da, db)) + norm(cross(ca, cb)) * dot(da, db)) /
                     (norm(ca) * norm(cb) * norm(da) * norm(db));
    worst = std::min(worst, s);
  }
  return worst;
}

/// Mean length of the edges with at least one new endpoint, and their count.
std::pair<double, std::size_t> mean_new_edge(const Hole& h, const RefinedPatch& r, double min_x = -1e300,
                                             double max_x = 1e300) {
  const Points all = with_new(h, r);
  std::set<uint64_t> edges;
  for (const Tri& t : r.triangles)
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3];
      const double mx = 0.5 * (all.at(a).x + all.at(b).x);
      if ((a >= h.p.size() || b >= h.p.size()) && mx >= min_x && mx <= max_x) edges.insert(undirected(a, b));
    }
  double sum = 0;
  for (uint64_t e : edges) sum += norm(all.at(static_cast<uint32_t>(e >> 32)) - all.at(static_cast<uint32_t>(e)));
  return {edges.empty() ? 0.0 : sum / static_cast<double>(edges.size()), edges.size()};
}

/// Shoelace area of the loop (planar, z = 0), from the actual coordinates.
double polygon_area(const Hole& h) {
  double a = 0;
  for (std::size_t i = 0; i < h.loop.size(); ++i) {
    const V3 p = h.p.at(h.loop[i]), q = h.p.at(h.loop[(i + 1) % h.loop.size()]);
    a += p.x * q.y - q.x * p.y;
  }
  return 0.5 * std::abs(a);
}

/// Every new vertex of a planar convex loop: z exactly 0 and strictly inside (exact orient2d).
void check_inside_planar(const Hole& h, const RefinedPatch& r, bool ccw = true) {
  const std::size_t n = h.loop.size();
  for (std::size_t k = 0; 3 * k < r.new_positions.size(); ++k) {
    const double* v = &r.new_positions[3 * k];
    INFO("new vertex " << k);
    CHECK(v[2] == 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double* a = h.p.ptr(h.loop[i]);
      const double* b = h.p.ptr(h.loop[(i + 1) % n]);
      const double pa[2] = {a[0], a[1]}, pb[2] = {b[0], b[1]}, pv[2] = {v[0], v[1]};
      CHECK(gravifix::exact::orient2d(pa, pb, pv) == (ccw ? 1 : -1));
    }
  }
}

// CPU seconds (gftest::cpu_seconds: a busy machine stretches only wall time), divided by the
// build's slowdown so the bounds below hold for Release figures in a Debug build too.
double seconds_for(const std::function<void()>& f) {
  const double t0 = gftest::cpu_seconds();
  f();
  return (gftest::cpu_seconds() - t0) / gftest::kBuildSlowdown;
}

}  // namespace

TEST_CASE("a large planar 64-gon is refined into a valid disk of the polygon's area at the rim's scale",
          "[refine]") {
  const Hole h = polygon(64, 10.0, 0.5);
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  const std::size_t num_new = r.new_positions.size() / 3;
  INFO("new vertices " << num_new << ", triangles " << r.triangles.size());
  // About area / (equilateral triangle of edge ~0.6) / 2 vertices; a loose bracket.
  CHECK(num_new > 200);
  CHECK(num_new < 2000);
  check_valid(h, r);
  check_inside_planar(h, r);
  const Points all = with_new(h, r);
  for (const Tri& t : r.triangles) CHECK(all.normal(t).z > 0);  // the input's orientation (+z)
  CHECK(total_area(all, r.triangles) == Approx(polygon_area(h)).epsilon(1e-9));
  const auto [mean, count] = mean_new_edge(h, r);
  INFO("mean new edge " << mean << " over " << count);
  CHECK(mean > 0.25);
  CHECK(mean < 1.0);
  // Every edge a flip may change is locally Delaunay (up to the flip tolerance).
  CHECK(worst_delaunay(h, r) > -1e-9);
}

TEST_CASE("a clockwise loop keeps its orientation", "[refine]") {
  const Hole h = polygon(48, 5.0, 0.4, 0.0, /*reversed=*/true);
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  REQUIRE(r.new_positions.size() > 0);
  check_valid(h, r);
  check_inside_planar(h, r, /*ccw=*/false);
  const Points all = with_new(h, r);
  for (const Tri& t : r.triangles) CHECK(all.normal(t).z < 0);
  CHECK(total_area(all, r.triangles) == Approx(polygon_area(h)).epsilon(1e-9));
}

TEST_CASE("a hole smaller than its scale is returned unchanged", "[refine]") {
  for (uint32_t n : {3u, 4u, 7u}) {
    INFO("n = " << n);
    const Hole h = polygon(n, 1.0, 5.0);
    const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
    CHECK(r.new_positions.empty());
    CHECK(r.triangles == h.patch);
  }
  // A single large triangle is split, and then valid.
  const Hole big = polygon(3, 10.0, 0.5);
  const RefinedPatch r = refine_patch(big.p.xyz.data(), big.p.size(), big.loop, big.scale, big.patch);
  CHECK(r.new_positions.size() > 0);
  check_valid(big, r);
  check_inside_planar(big, r);
}

TEST_CASE("refinement is deterministic", "[refine]") {
  for (double lift : {0.0, 2.0}) {
    const Hole h = polygon(64, 10.0, 0.5, lift);
    const RefinedPatch a = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
    const RefinedPatch b = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
    CHECK(a.new_positions == b.new_positions);
    CHECK(a.triangles == b.triangles);
  }
}

TEST_CASE("a curved (saddle) loop gives a valid oriented patch at the rim's scale", "[refine]") {
  const Hole h = polygon(64, 10.0, 0.5, 3.0);
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  REQUIRE(r.new_positions.size() / 3 > 200);
  check_valid(h, r);
  for (std::size_t k = 0; 3 * k < r.new_positions.size(); ++k) {
    const double x = r.new_positions[3 * k], y = r.new_positions[3 * k + 1], z = r.new_positions[3 * k + 2];
    CHECK(x * x + y * y < 100.0);
    CHECK(std::abs(z) <= 3.0);
  }
  const auto [mean, count] = mean_new_edge(h, r);
  INFO("mean new edge " << mean << " over " << count);
  CHECK(mean > 0.25);
  CHECK(mean < 1.0);
}

TEST_CASE("jittered curved loops with uneven scales give valid patches", "[refine]") {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    const auto jitter = [&] { return rng() / 4294967296.0 - 0.5; };  // fixed by the standard
    const uint32_t n = 120;
    const double radius = 10, spacing = 2 * kPi * radius / n;
    Hole h;
    for (uint32_t i = 0; i < n; ++i) {
      const double a = 2 * kPi * i / n, r = radius + 0.4 * spacing * jitter();
      h.loop.push_back(h.p.add(r * std::cos(a), r * std::sin(a), 2 * std::sin(3 * a) + 0.4 * spacing * jitter()));
      h.scale.push_back(spacing * (1 + 0.6 * jitter()));
    }
    HoleLoop hl;
    hl.vertices = h.loop;
    hl.opposite.assign(n, kNoVertex);
    h.patch = triangulate_hole(h.p.xyz.data(), hl);
    const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
    CHECK(r.new_positions.size() / 3 > 500);
    check_valid(h, r);
  }
}

TEST_CASE("a loop through a pinch vertex twice keeps both lobes' loop edges", "[refine]") {
  // Two circular lobes of radius 3 touching at vertex 0 (as in test_hole_fill). No triangulation of
  // such a loop is free of overlap at the pinch (its triangles that span the lobes fold), so only
  // the structure is checked: loop edges kept, manifold, oriented, nothing degenerate.
  Hole h;
  const uint32_t c = h.p.add(0, 0);
  for (int lobe = 0; lobe < 2; ++lobe) {
    const double cx = lobe == 0 ? 3.0 : -3.0;
    h.loop.push_back(c);
    for (int i = 1; i < 40; ++i) {
      const double t = (lobe == 0 ? kPi : 0.0) + 2 * kPi * i / 40;
      h.loop.push_back(h.p.add(cx + 3 * std::cos(t), 3 * std::sin(t)));
    }
  }
  h.scale.assign(h.loop.size(), 0.4);
  HoleLoop hl;
  hl.vertices = h.loop;
  hl.opposite.assign(h.loop.size(), kNoVertex);
  // Small pieces, as in test_hole_fill: the splitter keeps the two copies of 0 in different
  // pieces, so the patch is manifold (one DP over the whole loop can repeat a chord at the pinch,
  // and refine_patch returns such a patch unchanged).
  gravifix::HoleFillOptions fill_options;
  fill_options.max_exact_vertices = 10;
  h.patch = triangulate_hole(h.p.xyz.data(), hl, fill_options);
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  CHECK(r.new_positions.size() / 3 > 50);
  check_valid(h, r);
}

TEST_CASE("the scale blends from the rim: a finer side gets finer triangles", "[refine]") {
  Hole h = polygon(96, 10.0, 0.0);
  for (std::size_t i = 0; i < h.loop.size(); ++i) h.scale[i] = h.p.at(h.loop[i]).x < 0 ? 0.3 : 1.2;
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  check_valid(h, r);
  check_inside_planar(h, r);
  const auto [left, nl] = mean_new_edge(h, r, -1e300, -5.0);
  const auto [right, nr] = mean_new_edge(h, r, 5.0, 1e300);
  INFO("left " << left << " (" << nl << " edges), right " << right << " (" << nr << " edges)");
  REQUIRE(nl > 0);
  REQUIRE(nr > 0);
  CHECK(left < 0.75 * right);
}

TEST_CASE("max_new_vertices caps the refinement", "[refine]") {
  const Hole h = polygon(64, 10.0, 0.5);
  for (uint32_t cap : {0u, 1u, 10u, 100u}) {
    INFO("cap " << cap);
    PatchRefineOptions opt;
    opt.max_new_vertices = cap;
    const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch, opt);
    CHECK(r.new_positions.size() == 3 * cap);
    check_valid(h, r);
    check_inside_planar(h, r);
  }
  // Ids stay below UINT32_MAX: only as many vertices as fit are added.
  PatchRefineOptions opt;
  const RefinedPatch r = refine_patch(h.p.xyz.data(), UINT32_MAX - 5, h.loop, h.scale, h.patch, opt);
  CHECK(r.new_positions.size() == 3 * 5);
  for (const Tri& t : r.triangles)
    for (uint32_t v : t) CHECK(v != UINT32_MAX);
}

TEST_CASE("density: a larger alpha gives more vertices, a non-positive one none", "[refine]") {
  const Hole h = polygon(64, 10.0, 0.5);
  std::vector<std::size_t> counts;
  for (double alpha : {1.0, std::numbers::sqrt2, 2.0}) {
    PatchRefineOptions opt;
    opt.density = alpha;
    const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch, opt);
    check_valid(h, r);
    counts.push_back(r.new_positions.size() / 3);
  }
  CHECK(counts[0] < counts[1]);
  CHECK(counts[1] < counts[2]);
  for (double alpha : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    PatchRefineOptions opt;
    opt.density = alpha;
    const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch, opt);
    CHECK(r.new_positions.empty());
    CHECK(r.triangles == h.patch);
  }
}

TEST_CASE("invalid scales fall back to the mean of the valid ones; unusable input comes back unchanged",
          "[refine]") {
  const Hole h = polygon(64, 10.0, 0.5);
  const RefinedPatch ref = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  std::vector<double> holes_in_scale = h.scale;
  holes_in_scale[3] = 0.0;
  holes_in_scale[10] = std::numeric_limits<double>::quiet_NaN();
  holes_in_scale[20] = -1.0;
  holes_in_scale[30] = std::numeric_limits<double>::infinity();
  holes_in_scale.resize(60);  // the last four are missing
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, holes_in_scale, h.patch);
  CHECK(r.new_positions == ref.new_positions);
  CHECK(r.triangles == ref.triangles);

  const auto unchanged = [&](const std::vector<double>& scale, const std::vector<Tri>& patch) {
    const RefinedPatch u = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, scale, patch);
    CHECK(u.new_positions.empty());
    CHECK(u.triangles == patch);
  };
  unchanged(std::vector<double>(64, 0.0), h.patch);  // no valid scale
  unchanged({}, h.patch);
  std::vector<Tri> foreign = h.patch;  // a vertex that is not on the loop
  foreign[0][0] = 1000;
  unchanged(h.scale, foreign);
  std::vector<Tri> twice = h.patch;  // a directed edge in two triangles
  twice.push_back(twice[0]);
  unchanged(h.scale, twice);
  std::vector<Tri> repeated = h.patch;  // a repeated id
  repeated[0][1] = repeated[0][0];
  unchanged(h.scale, repeated);
  unchanged(h.scale, {});
}

TEST_CASE("optional umbrella fairing keeps a planar convex patch planar, inside and unfolded", "[refine]") {
  const Hole h = polygon(64, 10.0, 0.5);
  const RefinedPatch plain = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch);
  PatchRefineOptions opt;
  opt.fairing_iterations = 50;
  const RefinedPatch r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch, opt);
  CHECK(r.triangles == plain.triangles);  // fairing moves vertices only
  CHECK(r.new_positions != plain.new_positions);
  check_valid(h, r);
  check_inside_planar(h, r);
  const Points all = with_new(h, r);
  for (const Tri& t : r.triangles) CHECK(all.normal(t).z > 0);
  CHECK(total_area(all, r.triangles) == Approx(polygon_area(h)).epsilon(1e-9));
}

TEST_CASE("patches of a few thousand triangles refine fast", "[refine]") {
  for (double lift : {0.0, 3.0}) {
    const Hole h = polygon(256, 10.0, 0.4, lift);
    RefinedPatch r;
    const double s = seconds_for([&] { r = refine_patch(h.p.xyz.data(), h.p.size(), h.loop, h.scale, h.patch); });
    INFO("lift " << lift << ": " << r.triangles.size() << " triangles, " << r.new_positions.size() / 3
                 << " new vertices in " << s << " s");
    CHECK(r.triangles.size() > 2000);
    check_valid(h, r);
    // Measured 3-6 ms in Release; the bound leaves room for a slow machine but not for a
    // quadratic step.
    CHECK(s < 0.1);
  }
}
