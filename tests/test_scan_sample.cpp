// The sample is checked with small local edge maps rather than the project's diagnosis, so a bug in
// one cannot hide a bug in the other.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <set>
#include <vector>

#include "sample/scan_sample.hpp"

using gravifix::IndexedMesh;
using gravifix::ScanSampleOptions;

namespace {

uint64_t directed(uint32_t a, uint32_t b) {
  return (static_cast<uint64_t>(a) << 32) | b;
}

std::vector<uint64_t> sorted_directed_edges(const IndexedMesh& m) {
  std::vector<uint64_t> edges;
  edges.reserve(m.triangles.size());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    for (int e = 0; e < 3; ++e) edges.push_back(directed(t[e], t[(e + 1) % 3]));
  }
  std::sort(edges.begin(), edges.end());
  return edges;
}

bool contains(const std::vector<uint64_t>& sorted, uint64_t key) {
  return std::binary_search(sorted.begin(), sorted.end(), key);
}

std::size_t components(const IndexedMesh& m) {
  std::vector<uint32_t> parent(m.vertex_count());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<uint8_t> used(m.vertex_count(), 0);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    for (int c = 0; c < 3; ++c) used[t[c]] = 1;
    parent[find(t[0])] = find(t[1]);
    parent[find(t[1])] = find(t[2]);
  }
  std::size_t roots = 0;
  for (uint32_t v = 0; v < m.vertex_count(); ++v) roots += used[v] && find(v) == v;
  return roots;
}

std::size_t unreferenced(const IndexedMesh& m) {
  std::vector<uint8_t> used(m.vertex_count(), 0);
  for (uint32_t v : m.triangles) used[v] = 1;
  return static_cast<std::size_t>(std::count(used.begin(), used.end(), 0));
}

bool has_repeated_index(const uint32_t* t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
}

double signed_volume(const IndexedMesh& m) {
  double six_v = 0;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const double* p[3];
    for (int c = 0; c < 3; ++c) p[c] = &m.positions[3 * static_cast<std::size_t>(m.triangles[3 * f + c])];
    six_v += p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
             p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
             p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
  }
  return six_v / 6.0;
}

// The header's formula, restated: rings of L vertices plus the top and bottom broken edges.
uint64_t expected_closed_faces(uint32_t rows, uint32_t cols) {
  const uint64_t half = cols / 2;
  const uint64_t layers = std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(half * 7.0 / 127.0)));
  const uint64_t arc = half - layers;
  return 2ull * rows * (2 * half) + 4 * layers * arc;
}

void check_closed(const IndexedMesh& m) {
  for (std::size_t f = 0; f < m.face_count(); ++f) REQUIRE_FALSE(has_repeated_index(&m.triangles[3 * f]));
  const auto edges = sorted_directed_edges(m);
  // Each directed edge once and its reverse once: every edge has two faces traversing it oppositely.
  REQUIRE(std::adjacent_find(edges.begin(), edges.end()) == edges.end());
  std::size_t unpaired = 0;
  for (uint64_t e : edges)
    unpaired += !contains(edges, directed(static_cast<uint32_t>(e), static_cast<uint32_t>(e >> 32)));
  CHECK(unpaired == 0);
  CHECK(components(m) == 1);
  CHECK(unreferenced(m) == 0);
  CHECK(m.vertex_count() == m.face_count() / 2 + 2);  // genus 0
  // Outward normals: a positive enclosed volume near 120 x 115 x 7 mm.
  const double volume = signed_volume(m);
  CHECK(volume > 0.7 * 120 * 115 * 7);
  CHECK(volume < 1.3 * 120 * 115 * 7);
}

}  // namespace

TEST_CASE("scan sample is deterministic for the same options", "[sample]") {
  ScanSampleOptions o;
  o.rows = 60;
  o.cols = 120;
  const IndexedMesh a = gravifix::make_scan_sample(o);
  const IndexedMesh b = gravifix::make_scan_sample(o);
  CHECK(a.positions == b.positions);
  CHECK(a.colors == b.colors);
  CHECK(a.triangles == b.triangles);
  o.seed = 2;
  const IndexedMesh c = gravifix::make_scan_sample(o);
  CHECK(a.positions != c.positions);
}

TEST_CASE("scan sample without holes or defects is closed and consistently oriented", "[sample]") {
  ScanSampleOptions o;
  o.holes = 0;
  o.defects = false;
  SECTION("default grid") {
    check_closed(gravifix::make_scan_sample(o));
  }
  SECTION("odd rows and cols") {
    o.rows = 81;
    o.cols = 163;
    check_closed(gravifix::make_scan_sample(o));
  }
  SECTION("smallest grid") {
    o.rows = 1;
    o.cols = 1;
    check_closed(gravifix::make_scan_sample(o));
  }
}

TEST_CASE("scan sample holes are simple boundary loops", "[sample]") {
  ScanSampleOptions o;
  o.defects = false;
  const auto holes = GENERATE(1u, 3u, 9u);
  o.holes = holes;
  o.seed = GENERATE(as<uint64_t>{}, 1, 7);
  const IndexedMesh m = gravifix::make_scan_sample(o);
  for (std::size_t f = 0; f < m.face_count(); ++f) REQUIRE_FALSE(has_repeated_index(&m.triangles[3 * f]));
  const auto edges = sorted_directed_edges(m);
  REQUIRE(std::adjacent_find(edges.begin(), edges.end()) == edges.end());

  // Boundary edges are directed edges without their reverse; following them must give `holes`
  // loops, with every boundary vertex on exactly two of them (one in, one out).
  std::vector<uint32_t> out_count(m.vertex_count(), 0), in_count(m.vertex_count(), 0);
  std::vector<uint32_t> next(m.vertex_count(), UINT32_MAX);
  std::size_t boundary = 0;
  for (uint64_t e : edges) {
    const auto a = static_cast<uint32_t>(e >> 32), b = static_cast<uint32_t>(e);
    if (contains(edges, directed(b, a))) continue;
    ++boundary;
    ++out_count[a];
    ++in_count[b];
    next[a] = b;
  }
  CHECK(boundary > 0);
  for (uint32_t v = 0; v < m.vertex_count(); ++v) {
    if (out_count[v] + in_count[v] == 0) continue;
    REQUIRE(out_count[v] == 1);
    REQUIRE(in_count[v] == 1);
  }
  std::vector<uint8_t> seen(m.vertex_count(), 0);
  std::size_t loops = 0;
  for (uint32_t v = 0; v < m.vertex_count(); ++v) {
    if (out_count[v] == 0 || seen[v]) continue;
    ++loops;
    for (uint32_t w = v; !seen[w]; w = next[w]) seen[w] = 1;
  }
  CHECK(loops == holes);
  CHECK(components(m) == 1);
  CHECK(unreferenced(m) == 0);
  // A disk removed from a closed genus-0 surface: V - E + F = 2 - holes.
  const auto v_count = static_cast<int64_t>(m.vertex_count()), f_count = static_cast<int64_t>(m.face_count());
  const int64_t e_count = (3 * f_count + static_cast<int64_t>(boundary)) / 2;
  CHECK(v_count - e_count + f_count == 2 - static_cast<int64_t>(holes));
}

TEST_CASE("scan sample has terracotta colours with opaque alpha", "[sample]") {
  const IndexedMesh m = gravifix::make_scan_sample();
  REQUIRE(m.has_colors());
  REQUIRE(m.colors.size() == 4 * m.vertex_count());
  double sum[3] = {0, 0, 0};
  std::set<uint32_t> distinct;
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    REQUIRE(m.colors[4 * v + 3] == 255);
    for (int c = 0; c < 3; ++c) sum[c] += m.colors[4 * v + c];
    distinct.insert((uint32_t{m.colors[4 * v]} << 16) | (uint32_t{m.colors[4 * v + 1]} << 8) |
                    m.colors[4 * v + 2]);
  }
  const double n = static_cast<double>(m.vertex_count());
  const double r = sum[0] / n, g = sum[1] / n, b = sum[2] / n;
  CHECK(r > 130);
  CHECK(r < 210);
  CHECK(r > g + 30);
  CHECK(g > b + 10);
  CHECK(distinct.size() > 500);  // noise, not flat colour
}

TEST_CASE("scan sample face count follows the stated formula", "[sample]") {
  // faces = 2 * rows * L + 4 * T * C with half = cols / 2, T = max(1, round(half * 7 / 127)),
  // C = half - T, L = 2 * half.
  for (const auto& rc : {std::array<uint32_t, 2>{120, 240}, {81, 163}, {200, 400}, {50, 300}}) {
    ScanSampleOptions o;
    o.rows = rc[0];
    o.cols = rc[1];
    o.holes = 0;
    o.defects = false;
    const uint64_t expected = expected_closed_faces(rc[0], rc[1]);
    CHECK(gravifix::scan_sample_closed_face_count(o) == expected);
    const IndexedMesh closed = gravifix::make_scan_sample(o);
    CHECK(closed.face_count() == expected);
    const double nominal = 2.0 * rc[0] * rc[1];
    CHECK(static_cast<double>(expected) >= nominal * 0.99);
    // The broken edge adds ~5.5% at the usual 1:2 aspect, more for wide grids.
    if (rc[1] <= 2 * rc[0] + 2) CHECK(static_cast<double>(expected) <= 1.07 * nominal);

    // Holes only remove faces; defects add exactly 14.
    o.holes = 3;
    const IndexedMesh holed = gravifix::make_scan_sample(o);
    CHECK(holed.face_count() < expected);
    CHECK(holed.face_count() > expected * 97 / 100);
    o.defects = true;
    CHECK(gravifix::make_scan_sample(o).face_count() == holed.face_count() + 14);
  }
}

TEST_CASE("scan sample defects are present", "[sample]") {
  const IndexedMesh m = gravifix::make_scan_sample();
  std::size_t repeated = 0, collinear = 0;
  std::vector<std::array<uint32_t, 4>> keyed;  // sorted corners + face, to find duplicates
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    if (has_repeated_index(t)) {
      ++repeated;
      continue;
    }
    const double* p[3];
    for (int c = 0; c < 3; ++c) p[c] = &m.positions[3 * static_cast<std::size_t>(t[c])];
    double u[3], w[3];
    for (int c = 0; c < 3; ++c) {
      u[c] = p[1][c] - p[0][c];
      w[c] = p[2][c] - p[0][c];
    }
    collinear +=
        u[1] * w[2] - u[2] * w[1] == 0 && u[2] * w[0] - u[0] * w[2] == 0 && u[0] * w[1] - u[1] * w[0] == 0;
    std::array<uint32_t, 4> k{t[0], t[1], t[2], static_cast<uint32_t>(f)};
    std::sort(k.begin(), k.begin() + 3);
    keyed.push_back(k);
  }
  CHECK(repeated == 1);
  CHECK(collinear == 1);
  std::sort(keyed.begin(), keyed.end());
  std::size_t reversed_duplicates = 0;
  for (std::size_t i = 0; i + 1 < keyed.size(); ++i) {
    if (!std::equal(keyed[i].begin(), keyed[i].begin() + 3, keyed[i + 1].begin())) continue;
    const uint32_t* a = &m.triangles[3 * static_cast<std::size_t>(keyed[i][3])];
    const uint32_t* b = &m.triangles[3 * static_cast<std::size_t>(keyed[i + 1][3])];
    // Reversed winding: b's cyclic order is a's backwards.
    const bool same =
        (a[0] == b[0] && a[1] == b[1]) || (a[0] == b[1] && a[1] == b[2]) || (a[0] == b[2] && a[1] == b[0]);
    reversed_duplicates += !same;
  }
  CHECK(reversed_duplicates == 1);
  CHECK(components(m) == 2);  // the floating island
  CHECK(unreferenced(m) == 0);

  // Edges with a third face: the fin (and the duplicate's three edges).
  std::vector<uint64_t> undirected;
  for (uint64_t e : sorted_directed_edges(m)) {
    const auto a = static_cast<uint32_t>(e >> 32), b = static_cast<uint32_t>(e);
    if (a != b) undirected.push_back(directed(std::min(a, b), std::max(a, b)));
  }
  std::sort(undirected.begin(), undirected.end());
  std::size_t crowded = 0;
  for (std::size_t i = 0; i < undirected.size();) {
    std::size_t j = i;
    while (j < undirected.size() && undirected[j] == undirected[i]) ++j;
    crowded += j - i > 2;
    i = j;
  }
  CHECK(crowded >= 4);

  // The crack: vertices sharing exact coordinates.
  std::vector<std::array<double, 3>> pts(m.vertex_count());
  for (std::size_t v = 0; v < m.vertex_count(); ++v)
    pts[v] = {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
  std::sort(pts.begin(), pts.end());
  const auto copies = static_cast<std::size_t>(pts.end() - std::unique(pts.begin(), pts.end()));
  CHECK(copies >= 3);
}

TEST_CASE("scan_sample_options_for_faces hits the target", "[sample]") {
  const ScanSampleOptions o = gravifix::scan_sample_options_for_faces(4'000'000);
  CHECK(o.cols >= 2 * o.rows * 9 / 10);
  CHECK(o.cols <= 2 * o.rows * 11 / 10);
  const IndexedMesh m = gravifix::make_scan_sample(o);
  CHECK(std::abs(static_cast<double>(m.face_count()) - 4e6) <= 0.05 * 4e6);
  CHECK(m.vertex_count() * 2 == Approx(m.face_count()).epsilon(0.01));
}
