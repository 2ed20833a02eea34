// Tests for src/mesh/hole_fill (Liepa 2003 hole triangulation). The patches are checked with small
// local edge maps, a brute-force search over all triangulations of small polygons and a plain
// reference implementation of Liepa's recurrence, never with the implementation's own weight code,
// so a bug in one cannot hide a bug in the other.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "mesh/exact_predicates.hpp"
#include "mesh/hole_fill.hpp"
#include "mesh/vec3.hpp"
#include "test_util.hpp"

using gravifix::HoleFillOptions;
using gravifix::HoleLoop;
using gravifix::kNoVertex;
using gravifix::triangulate_hole;
using Tri = std::array<uint32_t, 3>;

namespace {

constexpr double kPi = std::numbers::pi;

using V3 = gravifix::Vec3;
using gravifix::cross;
using gravifix::dot;
using gravifix::norm;

/// Uniform double in [lo, hi) from the raw generator output, which the standard fixes (unlike
/// std::uniform_real_distribution), so the test data is the same with every standard library.
double uniform(std::mt19937& rng, double lo, double hi) { return lo + (hi - lo) * (rng() / 4294967296.0); }

/// Positions as the flat xyz array triangulate_hole takes.
struct Points {
  std::vector<double> xyz;
  uint32_t add(double x, double y, double z = 0) {
    xyz.insert(xyz.end(), {x, y, z});
    return static_cast<uint32_t>(xyz.size() / 3 - 1);
  }
  V3 at(uint32_t v) const { return {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]}; }
  V3 normal(const Tri& t) const { return cross(at(t[1]) - at(t[0]), at(t[2]) - at(t[0])); }
  double area(const Tri& t) const { return 0.5 * norm(normal(t)); }
  bool collinear(const Tri& t) const {
    return gravifix::exact::collinear3d(&xyz[3 * t[0]], &xyz[3 * t[1]], &xyz[3 * t[2]]);
  }
};

uint64_t directed(uint32_t a, uint32_t b) { return (static_cast<uint64_t>(a) << 32) | b; }
uint64_t undirected(uint32_t a, uint32_t b) { return a < b ? directed(a, b) : directed(b, a); }

double total_area(const Points& p, const std::vector<Tri>& tris) {
  double a = 0;
  for (const Tri& t : tris) a += p.area(t);
  return a;
}

/// The structural contract for a loop of distinct vertex ids: n-2 triangles, every loop edge used
/// exactly once and in the loop's direction, no loop edge used reversed, and every other edge
/// shared by exactly two triangles in opposite directions (a manifold, consistently oriented disk).
void check_disk(const HoleLoop& loop, const std::vector<Tri>& tris) {
  const std::size_t n = loop.vertices.size();
  REQUIRE(tris.size() == n - 2);
  std::map<uint64_t, int> half;
  for (const Tri& t : tris) {
    CHECK(t[0] != t[1]);
    CHECK(t[1] != t[2]);
    CHECK(t[0] != t[2]);
    for (int c = 0; c < 3; ++c) ++half[directed(t[c], t[(c + 1) % 3])];
  }
  std::set<uint64_t> loop_edges;
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t a = loop.vertices[i], b = loop.vertices[(i + 1) % n];
    loop_edges.insert(directed(a, b));
    CHECK(half[directed(a, b)] == 1);
    CHECK(half[directed(b, a)] == 0);
  }
  for (const auto& [key, count] : half) {
    if (count == 0 || loop_edges.count(key)) continue;
    const uint32_t a = static_cast<uint32_t>(key >> 32), b = static_cast<uint32_t>(key);
    INFO("internal edge " << a << " -> " << b);
    CHECK(count == 1);
    CHECK(half[directed(b, a)] == 1);
  }
}

/// Manifold condition for any loop (also one through a vertex twice): every unordered edge is used
/// by at most two faces, counting the existing face behind each loop edge, and no directed
/// halfedge twice.
void check_manifold_with_border(const HoleLoop& loop, const std::vector<Tri>& tris) {
  std::map<uint64_t, int> faces_on_edge, half;
  const std::size_t n = loop.vertices.size();
  for (std::size_t i = 0; i < n; ++i) ++faces_on_edge[undirected(loop.vertices[i], loop.vertices[(i + 1) % n])];
  for (const Tri& t : tris)
    for (int c = 0; c < 3; ++c) {
      ++faces_on_edge[undirected(t[c], t[(c + 1) % 3])];
      ++half[directed(t[c], t[(c + 1) % 3])];
    }
  for (const auto& [key, count] : faces_on_edge) {
    INFO("edge " << (key >> 32) << " - " << (key & 0xffffffffu));
    CHECK(count <= 2);
  }
  for (const auto& [key, count] : half) CHECK(count == 1);
}

double angle_between(const V3& a, const V3& b) {
  const double c = dot(a, b) / (norm(a) * norm(b));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

/// Largest angle between the normals of two faces sharing an edge: across internal edges of the
/// patch and, where `loop.opposite` names a face, across loop edges against the existing face.
double max_dihedral(const Points& p, const HoleLoop& loop, const std::vector<Tri>& tris) {
  std::map<uint64_t, V3> normal_of_half;
  for (const Tri& t : tris)
    for (int c = 0; c < 3; ++c) normal_of_half[directed(t[c], t[(c + 1) % 3])] = p.normal(t);
  const std::size_t n = loop.vertices.size();
  for (std::size_t i = 0; i < n && i < loop.opposite.size(); ++i) {
    if (loop.opposite[i] == kNoVertex) continue;
    const uint32_t a = loop.vertices[i], b = loop.vertices[(i + 1) % n];
    normal_of_half[directed(b, a)] = p.normal({b, a, loop.opposite[i]});
  }
  double worst = 0;
  for (const auto& [key, nrm] : normal_of_half) {
    const uint32_t a = static_cast<uint32_t>(key >> 32), b = static_cast<uint32_t>(key);
    const auto twin = normal_of_half.find(directed(b, a));
    if (twin != normal_of_half.end()) worst = std::max(worst, angle_between(nrm, twin->second));
  }
  return worst;
}

/// Every triangulation of the polygon loop[0..n-1] (Catalan many; small n only).
std::vector<std::vector<Tri>> all_triangulations(const std::vector<uint32_t>& ids) {
  std::function<std::vector<std::vector<Tri>>(std::size_t, std::size_t)> rec = [&](std::size_t i, std::size_t k) {
    if (k - i < 2) return std::vector<std::vector<Tri>>{{}};
    std::vector<std::vector<Tri>> result;
    for (std::size_t m = i + 1; m < k; ++m)
      for (const auto& left : rec(i, m))
        for (const auto& right : rec(m, k)) {
          std::vector<Tri> t = left;
          t.insert(t.end(), right.begin(), right.end());
          t.push_back({ids[i], ids[m], ids[k]});
          result.push_back(std::move(t));
        }
    return result;
  };
  return rec(0, ids.size() - 1);
}

std::vector<Tri> fan(const std::vector<uint32_t>& ids) {
  std::vector<Tri> t;
  for (std::size_t m = 1; m + 1 < ids.size(); ++m) t.push_back({ids[0], ids[m], ids[m + 1]});
  return t;
}

/// Liepa 2003's recurrence for a loop of distinct ids in general position (no degenerate
/// triangles): W(i, k) = min over i < m < k of (max(angle(i, m), angle(m, k), the dihedral angles
/// of triangle (i, m, k) with the best triangles of (i, m) and (m, k), or with the existing faces
/// across loop edges), area(i, m) + area(m, k) + area(i, m, k)), lexicographically.
std::vector<Tri> reference_liepa(const Points& p, const HoleLoop& loop) {
  const std::size_t n = loop.vertices.size();
  const auto& v = loop.vertices;
  struct Best {
    bool done = false;
    double angle = 0, area = 0;
    std::size_t m = 0;
  };
  std::vector<Best> memo(n * n);
  auto existing = [&](std::size_t j) {  // normal of the face across loop edge j, if any
    if (loop.opposite[j] == kNoVertex) return std::pair<bool, V3>{false, V3{0, 0, 0}};
    return std::pair<bool, V3>{true, p.normal({v[(j + 1) % n], v[j], loop.opposite[j]})};
  };
  std::function<const Best&(std::size_t, std::size_t)> solve = [&](std::size_t i, std::size_t k) -> const Best& {
    Best& b = memo[i * n + k];
    if (b.done || k - i < 2) return b;
    b.angle = INFINITY;
    for (std::size_t m = i + 1; m < k; ++m) {
      const Best &l = solve(i, m), &r = solve(m, k);
      const V3 nrm = p.normal({v[i], v[m], v[k]});
      double angle = std::max(l.angle, r.angle);
      const auto side = [&](std::size_t a, std::size_t c, const Best& sub) {
        if (c == a + 1) {
          const auto [has, e] = existing(a);
          if (has) angle = std::max(angle, angle_between(nrm, e));
        } else {
          angle = std::max(angle, angle_between(nrm, p.normal({v[a], v[sub.m], v[c]})));
        }
      };
      side(i, m, l);
      side(m, k, r);
      if (i == 0 && k == n - 1) {
        const auto [has, e] = existing(n - 1);
        if (has) angle = std::max(angle, angle_between(nrm, e));
      }
      const double area = l.area + r.area + 0.5 * norm(nrm);
      if (angle < b.angle || (angle == b.angle && area < b.area)) b.angle = angle, b.area = area, b.m = m;
    }
    b.done = true;
    return b;
  };
  std::vector<Tri> tris;
  std::vector<std::pair<std::size_t, std::size_t>> todo{{0, n - 1}};
  while (!todo.empty()) {
    const auto [i, k] = todo.back();
    todo.pop_back();
    const std::size_t m = solve(i, k).m;
    tris.push_back({v[i], v[m], v[k]});
    if (m - i >= 2) todo.push_back({i, m});
    if (k - m >= 2) todo.push_back({m, k});
  }
  return tris;
}

/// Triangles as a sorted list of rotations starting at their smallest id, for set comparison.
std::vector<Tri> canonical(std::vector<Tri> tris) {
  for (Tri& t : tris) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  std::sort(tris.begin(), tris.end());
  return tris;
}

/// Regular n-gon in the z = 0 plane, counter-clockwise seen from +z.
HoleLoop regular_polygon(Points& p, uint32_t n, double radius = 1.0) {
  HoleLoop loop;
  for (uint32_t i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    loop.vertices.push_back(p.add(radius * std::cos(a), radius * std::sin(a)));
  }
  loop.opposite.assign(n, kNoVertex);
  return loop;
}

double polygon_area_xy(const Points& p, const std::vector<uint32_t>& ids) {
  double a = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const V3 u = p.at(ids[i]), v = p.at(ids[(i + 1) % ids.size()]);
    a += u.x * v.y - v.x * u.y;
  }
  return 0.5 * a;
}

/// Noisy circle of n vertices (radius and height jitter of a fifth of the vertex spacing), as a
/// scan's hole rim might look; the jitter stays below the spacing so the rim does not zigzag back.
HoleLoop noisy_circle(Points& p, uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  const auto jitter = [&](std::mt19937& g) { return uniform(g, -1.0, 1.0); };
  const double radius = 10.0, spacing = 2 * kPi * radius / n;
  HoleLoop loop;
  for (uint32_t i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n, r = radius + 0.2 * spacing * jitter(rng);
    loop.vertices.push_back(p.add(r * std::cos(a), r * std::sin(a), 0.2 * spacing * jitter(rng)));
  }
  loop.opposite.assign(n, kNoVertex);
  return loop;
}

// CPU seconds (gftest::cpu_seconds: a busy machine stretches only wall time), divided by the
// build's slowdown so the bounds below hold for Release figures in a Debug build too.
double seconds_for(const std::function<void()>& f) {
  const double t0 = gftest::cpu_seconds();
  f();
  return (gftest::cpu_seconds() - t0) / gftest::kBuildSlowdown;
}

}  // namespace

TEST_CASE("fewer than three vertices give no triangles; three give the loop itself", "[holefill]") {
  Points p;
  const uint32_t a = p.add(0, 0), b = p.add(1, 0), c = p.add(0, 1);
  CHECK(triangulate_hole(p.xyz.data(), HoleLoop{{a, b}, {}}).empty());
  const auto tris = triangulate_hole(p.xyz.data(), HoleLoop{{a, b, c}, {}});  // no `opposite` at all
  REQUIRE(tris.size() == 1);
  check_disk(HoleLoop{{a, b, c}, {}}, tris);
}

TEST_CASE("planar square and regular polygons: a consistently oriented disk of the polygon's area",
          "[holefill]") {
  for (uint32_t n : {4u, 5u, 6u, 8u, 13u, 32u}) {
    INFO("n = " << n);
    Points p;
    const HoleLoop loop = regular_polygon(p, n);
    const auto tris = triangulate_hole(p.xyz.data(), loop);
    check_disk(loop, tris);
    CHECK(total_area(p, tris) == Approx(polygon_area_xy(p, loop.vertices)).epsilon(1e-12));
    for (const Tri& t : tris) CHECK(p.normal(t).z > 0);  // counter-clockwise loop: normals up
  }
}

TEST_CASE("a saddle loop gets a smaller worst dihedral angle than the naive fan", "[holefill]") {
  // Hole of radius 1 in the saddle z = h (x^2 - y^2) = h r^2 cos 2t, with a ring of existing faces
  // outside it (third corners at radius 1.4, on the saddle). Here the patch is the best of all
  // 132 triangulations and clearly better than the fan from vertex 0. (Liepa's DP is not optimal
  // for the worst angle in general, see the next test; e.g. with n = 12, h = 0.5 it is 1.08 rad
  // against the fan's 0.93, so the case is chosen, not typical of every saddle.)
  const uint32_t n = 8;
  const double h = 1.0;
  Points p;
  HoleLoop loop;
  for (uint32_t i = 0; i < n; ++i) {
    const double t = 2 * kPi * i / n;
    loop.vertices.push_back(p.add(std::cos(t), std::sin(t), h * std::cos(2 * t)));
  }
  for (uint32_t i = 0; i < n; ++i) {
    const double t = 2 * kPi * (i + 0.5) / n, r = 1.4;
    loop.opposite.push_back(p.add(r * std::cos(t), r * std::sin(t), h * r * r * std::cos(2 * t)));
  }
  const auto tris = triangulate_hole(p.xyz.data(), loop);
  check_disk(loop, tris);
  const double ours = max_dihedral(p, loop, tris), naive = max_dihedral(p, loop, fan(loop.vertices));
  double best = INFINITY;
  for (const auto& t : all_triangulations(loop.vertices)) best = std::min(best, max_dihedral(p, loop, t));
  INFO("max dihedral: patch " << ours << " rad, fan " << naive << " rad, best possible " << best << " rad");
  CHECK(ours < naive - 0.3);
  CHECK(ours == Approx(best).margin(1e-12));
}

TEST_CASE("the patch is Liepa's recurrence, as a plain reference implementation computes it",
          "[holefill]") {
  // Liepa's DP is exact for the area but not globally optimal for the worst dihedral angle (a
  // sub-polygon's best triangulation ignores the triangle its parent puts on the chord), so the
  // patch is compared with the recurrence itself, written without the implementation's pruning,
  // packed penalties or angle surrogate: acos angles, memoised recursion.
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 40; ++trial) {
    const uint32_t n = 4 + trial % 20;
    INFO("trial " << trial << ", n = " << n);
    Points p;
    HoleLoop loop;
    for (uint32_t i = 0; i < n; ++i) {
      const double t = 2 * kPi * i / n;
      loop.vertices.push_back(
          p.add(std::cos(t) + uniform(rng, -0.1, 0.1), std::sin(t) + uniform(rng, -0.1, 0.1), uniform(rng, -0.4, 0.4)));
    }
    for (uint32_t i = 0; i < n; ++i) {
      const double t = 2 * kPi * (i + 0.5) / n;
      loop.opposite.push_back(trial % 5 == 0 ? kNoVertex
                                             : p.add(1.6 * std::cos(t), 1.6 * std::sin(t), uniform(rng, -0.4, 0.4)));
    }
    const auto tris = triangulate_hole(p.xyz.data(), loop);
    check_disk(loop, tris);
    const auto ref = reference_liepa(p, loop);
    CHECK(canonical(tris) == canonical(ref));
  }
}

TEST_CASE("collinear boundary vertices never give an exactly degenerate triangle", "[holefill]") {
  SECTION("square with its side midpoints") {
    Points p;
    HoleLoop loop;
    for (auto [x, y] : std::vector<std::pair<double, double>>{{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}})
      loop.vertices.push_back(p.add(x, y));
    loop.opposite.assign(loop.vertices.size(), kNoVertex);
    const auto tris = triangulate_hole(p.xyz.data(), loop);
    check_disk(loop, tris);
    for (const Tri& t : tris) CHECK_FALSE(p.collinear(t));
    CHECK(total_area(p, tris) == Approx(4.0).epsilon(1e-12));
  }
  SECTION("rectangle with many points on every side, including inexact coordinates") {
    // 0.1 steps are not exact in binary, so the points are collinear in the exact sense only
    // where the coordinate held constant makes them so (the sides are axis-parallel).
    Points p;
    HoleLoop loop;
    const int k = 7;
    for (int i = 0; i < k; ++i) loop.vertices.push_back(p.add(0.1 * i, 0));
    for (int i = 0; i < k; ++i) loop.vertices.push_back(p.add(0.1 * k, 0.3 * i));
    for (int i = k; i > 0; --i) loop.vertices.push_back(p.add(0.1 * i, 0.3 * k));
    for (int i = k; i > 0; --i) loop.vertices.push_back(p.add(0, 0.3 * i));
    loop.opposite.assign(loop.vertices.size(), kNoVertex);
    const auto tris = triangulate_hole(p.xyz.data(), loop);
    check_disk(loop, tris);
    for (const Tri& t : tris) CHECK_FALSE(p.collinear(t));
    for (const Tri& t : tris) CHECK(p.normal(t).z > 0);
    CHECK(total_area(p, tris) == Approx(0.1 * k * 0.3 * k).epsilon(1e-12));
  }
  SECTION("a loop with no non-degenerate triangulation still gets n-2 triangles") {
    Points p;
    HoleLoop loop{{p.add(0, 0), p.add(1, 1, 1), p.add(2, 2, 2), p.add(3, 3, 3)}, {}};
    const auto tris = triangulate_hole(p.xyz.data(), loop);
    check_disk(loop, tris);
  }
}

TEST_CASE("patch orientation continues a planar grid through the hole", "[holefill]") {
  // 8 x 8 grid of vertices in z = 0, two counter-clockwise (+z) triangles per cell. An L-shaped
  // (non-convex) set of cells is removed; its rim has straight runs of collinear vertices.
  const uint32_t w = 8;
  Points p;
  for (uint32_t y = 0; y < w; ++y)
    for (uint32_t x = 0; x < w; ++x) p.add(x, y);
  const std::set<std::pair<uint32_t, uint32_t>> removed{{2, 2}, {3, 2}, {4, 2}, {2, 3}, {2, 4}, {3, 3}, {2, 5}};
  std::vector<Tri> faces;
  for (uint32_t y = 0; y + 1 < w; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      if (removed.count({x, y})) continue;
      const uint32_t v00 = y * w + x, v10 = v00 + 1, v01 = v00 + w, v11 = v01 + 1;
      faces.push_back({v00, v10, v11});
      faces.push_back({v00, v11, v01});
    }
  for (const Tri& f : faces) REQUIRE(p.normal(f).z > 0);

  // Boundary halfedges a -> b of the remaining faces (no twin), excluding the grid's outer rim.
  std::map<uint64_t, uint32_t> third;
  for (const Tri& f : faces)
    for (int c = 0; c < 3; ++c) third[directed(f[c], f[(c + 1) % 3])] = f[(c + 2) % 3];
  std::map<uint32_t, std::pair<uint32_t, uint32_t>> next;  // loop: b -> (a, third corner)
  auto on_rim = [&](uint32_t v) { return v % w == 0 || v % w == w - 1 || v / w == 0 || v / w == w - 1; };
  for (const auto& [key, c] : third) {
    const uint32_t a = static_cast<uint32_t>(key >> 32), b = static_cast<uint32_t>(key);
    if (third.count(directed(b, a)) || (on_rim(a) && on_rim(b))) continue;
    REQUIRE(next.count(b) == 0);  // the hole rim passes no vertex twice
    next[b] = {a, c};
  }
  // The patch loop runs against those halfedges: edge b -> a, with the face (a, b, c) across it.
  HoleLoop loop;
  uint32_t v = next.begin()->first;
  do {
    loop.vertices.push_back(v);
    loop.opposite.push_back(next.at(v).second);
    v = next.at(v).first;
  } while (v != loop.vertices.front());
  REQUIRE(loop.vertices.size() == next.size());
  REQUIRE(loop.vertices.size() == 14);  // perimeter of the staircase-shaped hole

  for (uint32_t max_exact : {200u, 5u}) {  // whole-loop DP, and split into pieces
    INFO("max_exact_vertices = " << max_exact);
    HoleFillOptions options;
    options.max_exact_vertices = max_exact;
    const auto tris = triangulate_hole(p.xyz.data(), loop, options);
    check_disk(loop, tris);
    for (const Tri& t : tris) {
      CHECK_FALSE(p.collinear(t));
      CHECK(dot(p.normal(t), V3{0, 0, 1}) > 0);  // same side as the grid's faces
    }
    CHECK(total_area(p, tris) == Approx(static_cast<double>(removed.size())).epsilon(1e-12));
    // Grid plus patch: every directed halfedge once, so the orientations agree along the rim.
    std::map<uint64_t, int> half;
    for (const Tri& f : faces)
      for (int c = 0; c < 3; ++c) ++half[directed(f[c], f[(c + 1) % 3])];
    for (const Tri& t : tris)
      for (int c = 0; c < 3; ++c) CHECK(++half[directed(t[c], t[(c + 1) % 3])] == 1);
    if (max_exact == 200) CHECK(max_dihedral(p, loop, tris) == 0.0);  // flat: no fold anywhere
  }
}

TEST_CASE("a loop through a pinch vertex twice avoids repeated-id triangles and duplicate edges",
          "[holefill]") {
  // Figure eight: two square lobes meeting at vertex 0. A chord between the two copies of 0 would
  // be a triangle with two equal ids; the chord 1 - 0(second copy) would repeat loop edge 0 -> 1.
  Points p;
  const uint32_t c = p.add(0, 0), a1 = p.add(1, 0), a2 = p.add(1, 1), a3 = p.add(0, 1), b1 = p.add(-1, 0),
                 b2 = p.add(-1, -1), b3 = p.add(0, -1);
  const HoleLoop loop{{c, a1, a2, a3, c, b1, b2, b3}, std::vector<uint32_t>(8, kNoVertex)};
  const auto tris = triangulate_hole(p.xyz.data(), loop);
  REQUIRE(tris.size() == 6);
  for (const Tri& t : tris) {
    CHECK(t[0] != t[1]);
    CHECK(t[1] != t[2]);
    CHECK(t[0] != t[2]);
    CHECK_FALSE(p.collinear(t));
  }
  check_manifold_with_border(loop, tris);
  // Each loop edge in the patch exactly once, in the loop's direction.
  std::map<uint64_t, int> half;
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) ++half[directed(t[k], t[(k + 1) % 3])];
  for (std::size_t i = 0; i < 8; ++i) CHECK(half[directed(loop.vertices[i], loop.vertices[(i + 1) % 8])] == 1);
}

TEST_CASE("a long loop through a pinch vertex twice is split without using the pinch as a chord",
          "[holefill]") {
  // Two circular lobes of 40 vertices touching at vertex 0; with pieces of at most 10 vertices the
  // splitter must not cut between the two copies of 0 (distance zero, but a degenerate chord).
  Points p;
  const uint32_t c = p.add(0, 0);
  HoleLoop loop;
  for (int lobe = 0; lobe < 2; ++lobe) {
    const double cx = lobe == 0 ? 1.0 : -1.0;
    loop.vertices.push_back(c);
    for (int i = 1; i < 40; ++i) {
      const double t = (lobe == 0 ? kPi : 0.0) + 2 * kPi * i / 40;
      loop.vertices.push_back(p.add(cx + std::cos(t), std::sin(t)));
    }
  }
  loop.opposite.assign(loop.vertices.size(), kNoVertex);
  HoleFillOptions options;
  options.max_exact_vertices = 10;
  const auto tris = triangulate_hole(p.xyz.data(), loop, options);
  REQUIRE(tris.size() == loop.vertices.size() - 2);
  for (const Tri& t : tris) {
    CHECK(t[0] != t[1]);
    CHECK(t[1] != t[2]);
    CHECK(t[0] != t[2]);
    CHECK_FALSE(p.collinear(t));
  }
  check_manifold_with_border(loop, tris);
}

TEST_CASE("loops longer than max_exact_vertices are split and stay valid", "[holefill]") {
  SECTION("small pieces on a planar polygon keep the exact area") {
    Points p;
    const HoleLoop loop = regular_polygon(p, 97);
    HoleFillOptions options;
    options.max_exact_vertices = 7;
    const auto tris = triangulate_hole(p.xyz.data(), loop, options);
    check_disk(loop, tris);
    for (const Tri& t : tris) CHECK(p.normal(t).z > 0);
    CHECK(total_area(p, tris) == Approx(polygon_area_xy(p, loop.vertices)).epsilon(1e-12));
  }
  SECTION("a dumbbell is cut at its waist") {
    // Two circles of radius 1 joined by a neck of width 0.2; the closest admissible pair is
    // across the neck, so no patch triangle spans a lobe (the patch stays inside the outline).
    Points p;
    HoleLoop loop;
    const int m = 60;
    for (int i = 0; i <= m; ++i) {  // right lobe, centre (2, 0), counter-clockwise from the lower neck
      const double t = kPi + 0.1 + (2 * kPi - 0.2) * i / m;
      loop.vertices.push_back(p.add(2 + std::cos(t), std::sin(t)));
    }
    for (int i = 0; i <= m; ++i) {  // left lobe, centre (-2, 0), from the upper neck back down
      const double t = 0.1 + (2 * kPi - 0.2) * i / m;
      loop.vertices.push_back(p.add(-2 + std::cos(t), std::sin(t)));
    }
    REQUIRE(polygon_area_xy(p, loop.vertices) > 0);
    loop.opposite.assign(loop.vertices.size(), kNoVertex);
    HoleFillOptions options;
    options.max_exact_vertices = 80;
    const auto tris = triangulate_hole(p.xyz.data(), loop, options);
    check_disk(loop, tris);
    for (const Tri& t : tris) CHECK(p.normal(t).z > 0);
    CHECK(total_area(p, tris) == Approx(polygon_area_xy(p, loop.vertices)).epsilon(1e-9));
  }
}

TEST_CASE("long noisy loops finish fast and are valid", "[holefill]") {
  for (uint32_t n : {200u, 3000u}) {
    INFO("n = " << n);
    Points p;
    const HoleLoop loop = noisy_circle(p, n, 7 + n);
    std::vector<Tri> tris;
    const double s = seconds_for([&] { tris = triangulate_hole(p.xyz.data(), loop); });
    INFO("took " << s << " s");
    check_disk(loop, tris);
    for (const Tri& t : tris) CHECK_FALSE(p.collinear(t));
    // Not every normal points up: with no faces around the rim, the many thin ears of a jittered
    // rim are steep and only their area is minimised (the worst angle is decided elsewhere).
    // The patch must still span the disk rather than fold over itself.
    CHECK(total_area(p, tris) == Approx(kPi * 100.0).epsilon(0.03));
    // Generous bounds (several times the measured Release times) that still catch a lost split.
    CHECK(s < (n == 200 ? 0.25 : 2.5));
  }
}
