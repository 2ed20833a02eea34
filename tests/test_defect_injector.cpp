// The defect injector, checked with small local edge maps (LocalStats below restates the
// MeshDiagnosis definitions independently), plus one cross-check against diagnose_mesh.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "sample/defect_injector.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/exact_predicates.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/triangle_intersection.hpp"

using gravifix::IndexedMesh;
using gravifix::ScanSampleOptions;
using namespace gravifix::inject;

namespace {

class Dsu {
 public:
  explicit Dsu(std::size_t n) : p_(n) { std::iota(p_.begin(), p_.end(), std::size_t{0}); }
  std::size_t find(std::size_t x) {
    while (p_[x] != x) x = p_[x] = p_[p_[x]];
    return x;
  }
  void unite(std::size_t a, std::size_t b) { p_[find(a)] = find(b); }

 private:
  std::vector<std::size_t> p_;
};

bool repeated(const uint32_t* t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

bool finite_vertex(const IndexedMesh& m, uint32_t v) {
  const double* p = &m.positions[3 * static_cast<std::size_t>(v)];
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// The counts of MeshDiagnosis, computed the plain way. Indices must be in range.
struct LocalStats {
  int64_t vertices = 0, faces = 0, shells = 0, boundary_edges = 0, boundary_loops = 0, nonmanifold_edges = 0,
          nonmanifold_vertices = 0, inconsistent_edges = 0, degenerate_faces = 0, repeated_index_faces = 0,
          duplicate_vertices = 0, duplicate_faces = 0, unreferenced_vertices = 0, invalid_vertices = 0, euler = 0;
};

LocalStats local_stats(const IndexedMesh& m) {
  LocalStats s;
  const std::size_t nv = m.vertex_count(), nf = m.face_count();
  s.vertices = static_cast<int64_t>(nv);
  s.faces = static_cast<int64_t>(nf);
  for (uint32_t x : m.triangles) REQUIRE(x < nv);

  std::vector<std::array<double, 3>> coords;
  for (uint32_t v = 0; v < nv; ++v) {
    if (!finite_vertex(m, v)) {
      ++s.invalid_vertices;
      continue;
    }
    const double* p = &m.positions[3 * static_cast<std::size_t>(v)];
    coords.push_back({p[0] + 0.0, p[1] + 0.0, p[2] + 0.0});  // + 0.0: -0 equals +0
  }
  std::sort(coords.begin(), coords.end());
  for (std::size_t i = 1; i < coords.size(); ++i) s.duplicate_vertices += coords[i] == coords[i - 1];

  std::vector<std::array<uint32_t, 3>> keys;
  std::vector<uint8_t> used(nv, 0);
  Dsu shells(nv);
  // edge (min, max) -> list of (face, directed a->b as stored)
  std::map<std::pair<uint32_t, uint32_t>, std::vector<std::pair<uint32_t, bool>>> edges;
  for (uint32_t f = 0; f < nf; ++f) {
    const uint32_t* t = &m.triangles[3 * static_cast<std::size_t>(f)];
    std::array<uint32_t, 3> k = {t[0], t[1], t[2]};
    std::sort(k.begin(), k.end());
    keys.push_back(k);
    for (int c = 0; c < 3; ++c) used[t[c]] = 1;
    shells.unite(t[0], t[1]);
    shells.unite(t[0], t[2]);
    if (repeated(t)) {
      ++s.repeated_index_faces;
      ++s.degenerate_faces;
      continue;
    }
    if (finite_vertex(m, t[0]) && finite_vertex(m, t[1]) && finite_vertex(m, t[2]) &&
        gravifix::exact::collinear3d(&m.positions[3 * static_cast<std::size_t>(t[0])],
                                     &m.positions[3 * static_cast<std::size_t>(t[1])],
                                     &m.positions[3 * static_cast<std::size_t>(t[2])]))
      ++s.degenerate_faces;
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back({f, a < b});
    }
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 1; i < keys.size(); ++i) s.duplicate_faces += keys[i] == keys[i - 1];
  for (uint32_t v = 0; v < nv; ++v) {
    if (!used[v]) ++s.unreferenced_vertices;
    else if (shells.find(v) == v) ++s.shells;
  }

  Dsu loops(nv);
  std::vector<uint8_t> on_boundary(nv, 0);
  for (const auto& [e, fs] : edges) {
    if (fs.size() == 1) {
      ++s.boundary_edges;
      on_boundary[e.first] = on_boundary[e.second] = 1;
      loops.unite(e.first, e.second);
    }
    if (fs.size() > 2) ++s.nonmanifold_edges;
    if (fs.size() == 2 && fs[0].second == fs[1].second) ++s.inconsistent_edges;
  }
  for (uint32_t v = 0; v < nv; ++v) s.boundary_loops += on_boundary[v] && loops.find(v) == v;

  // Non-manifold vertices: the faces at v, joined when they share an edge at v, in > 1 group.
  std::vector<std::vector<uint32_t>> at(nv);
  for (uint32_t f = 0; f < nf; ++f) {
    const uint32_t* t = &m.triangles[3 * static_cast<std::size_t>(f)];
    if (repeated(t)) continue;
    for (int c = 0; c < 3; ++c) at[t[c]].push_back(f);
  }
  for (uint32_t v = 0; v < nv; ++v) {
    const auto& fs = at[v];
    if (fs.size() < 2) continue;
    Dsu groups(fs.size());
    for (std::size_t i = 0; i < fs.size(); ++i)
      for (std::size_t j = i + 1; j < fs.size(); ++j) {
        const uint32_t* a = &m.triangles[3 * static_cast<std::size_t>(fs[i])];
        const uint32_t* b = &m.triangles[3 * static_cast<std::size_t>(fs[j])];
        int common = 0;
        for (int x = 0; x < 3; ++x)
          for (int y = 0; y < 3; ++y) common += a[x] != v && a[x] == b[y];
        if (common > 0) groups.unite(i, j);
      }
    std::size_t roots = 0;
    for (std::size_t i = 0; i < fs.size(); ++i) roots += groups.find(i) == i;
    s.nonmanifold_vertices += roots > 1;
  }
  s.euler = (s.vertices - s.unreferenced_vertices) - static_cast<int64_t>(edges.size()) +
            (s.faces - s.repeated_index_faces);
  return s;
}

// after - before must be exactly the report's expected effect (out-of-range faces dropped).
void check_effect(const IndexedMesh& before, const IndexedMesh& after_in, const InjectionReport& r) {
  IndexedMesh after = after_in;
  const ExpectedEffect e = r.total_effect();
  CHECK(static_cast<int64_t>(drop_out_of_range_faces(after)) == e.out_of_range_faces);
  const LocalStats a = local_stats(before), b = local_stats(after);
  CHECK(b.vertices - a.vertices == e.vertices);
  CHECK(b.faces - a.faces == e.faces);
  CHECK(b.shells - a.shells == e.shells);
  CHECK(b.boundary_edges - a.boundary_edges == e.boundary_edges);
  CHECK(b.boundary_loops - a.boundary_loops == e.boundary_loops);
  CHECK(b.nonmanifold_edges - a.nonmanifold_edges == e.nonmanifold_edges);
  CHECK(b.nonmanifold_vertices - a.nonmanifold_vertices == e.nonmanifold_vertices);
  CHECK(b.inconsistent_edges - a.inconsistent_edges == e.inconsistent_edges);
  CHECK(b.degenerate_faces - a.degenerate_faces == e.degenerate_faces);
  CHECK(b.repeated_index_faces - a.repeated_index_faces == e.repeated_index_faces);
  CHECK(b.duplicate_vertices - a.duplicate_vertices == e.duplicate_vertices);
  CHECK(b.duplicate_faces - a.duplicate_faces == e.duplicate_faces);
  CHECK(b.unreferenced_vertices - a.unreferenced_vertices == e.unreferenced_vertices);
  CHECK(b.invalid_vertices - a.invalid_vertices == e.invalid_vertices);
  CHECK(b.euler - a.euler == e.euler_characteristic);
}

// Array sizes agree, and every index is in range except the reported out-of-range corners.
void check_consistent(const IndexedMesh& m, const InjectionReport& r) {
  const std::size_t nv = m.vertex_count();
  REQUIRE(m.positions.size() == 3 * nv);
  REQUIRE(m.triangles.size() % 3 == 0);
  if (!m.colors.empty()) CHECK(m.colors.size() == 4 * nv);
  if (!m.quality.empty()) CHECK(m.quality.size() == nv);
  if (!m.face_flags.empty()) CHECK(m.face_flags.size() == m.face_count());
  std::set<uint32_t> bad_faces;
  for (const InjectedDefect& d : r.defects)
    if (d.kind == DefectKind::out_of_range_index) bad_faces.insert(d.added_faces.begin(), d.added_faces.end());
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * static_cast<std::size_t>(f)];
    if (bad_faces.count(f)) {
      CHECK(t[0] < nv);
      CHECK(t[1] < nv);
      CHECK(t[2] >= nv);
    } else {
      for (int c = 0; c < 3; ++c) REQUIRE(t[c] < nv);
    }
  }
  for (const InjectedDefect& d : r.defects) {
    for (uint32_t f : d.added_faces) CHECK(f < m.face_count());
    for (uint32_t f : d.changed_faces) CHECK(f < m.face_count());
    for (uint32_t v : d.added_vertices) CHECK(v < nv);
    for (uint32_t f : d.removed_faces) CHECK(r.face_map[f] == kRemoved);
    for (uint32_t v : d.removed_vertices) CHECK(r.vertex_map[v] == kRemoved);
  }
  REQUIRE(r.face_map.size() == r.original_faces);
  REQUIRE(r.vertex_map.size() == r.original_vertices);
}

// Out of line: GCC 12.2 -O2 SLP-vectorizes side-by-side float round trips away.
[[gnu::noinline]] bool is_float(double x) { return static_cast<double>(static_cast<float>(x)) == x; }

bool same_double(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Faces away from every defect are untouched: same corners (through vertex_map), same coordinates.
void check_far_faces_unchanged(const IndexedMesh& before, const IndexedMesh& after, const InjectionReport& r,
                               double radius) {
  const std::vector<uint8_t> near = near_defect_faces(before, r, radius);
  REQUIRE(near.size() == before.face_count());
  std::size_t far = 0, mismatched = 0;
  for (uint32_t f = 0; f < before.face_count(); ++f) {
    if (near[f]) continue;
    ++far;
    const uint32_t g = r.face_map[f];
    if (g == kRemoved) {
      ++mismatched;
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = before.triangles[3 * static_cast<std::size_t>(f) + c];
      const uint32_t w = after.triangles[3 * static_cast<std::size_t>(g) + c];
      if (r.vertex_map[v] != w) {
        ++mismatched;
        break;
      }
      for (int k = 0; k < 3; ++k)
        if (!same_double(before.positions[3 * std::size_t{v} + k], after.positions[3 * std::size_t{w} + k])) ++mismatched;
      if (before.has_colors())
        for (int k = 0; k < 4; ++k)
          if (before.colors[4 * std::size_t{v} + k] != after.colors[4 * std::size_t{w} + k]) ++mismatched;
    }
  }
  CHECK(mismatched == 0);
  CHECK(far > before.face_count() / 2);
}

// The final faces within `radius` of a point (all corners finite and in range).
std::vector<uint32_t> faces_near(const IndexedMesh& m, const std::array<double, 3>& c, double radius) {
  std::vector<uint32_t> out;
  for (uint32_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * static_cast<std::size_t>(f)];
    bool ok = true, close = false;
    for (int k = 0; k < 3 && ok; ++k) {
      ok = t[k] < m.vertex_count() && finite_vertex(m, t[k]);
      if (!ok) break;
      const double* p = &m.positions[3 * std::size_t{t[k]}];
      const double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
      close = close || dx * dx + dy * dy + dz * dz <= radius * radius;
    }
    if (ok && close) out.push_back(f);
  }
  return out;
}

// How many (added face, other face) pairs meet improperly (triangle_intersection's definition).
std::size_t improper_pairs(const IndexedMesh& m, const InjectedDefect& d, double radius) {
  std::size_t n = 0;
  const std::vector<uint32_t> others = faces_near(m, d.center, d.extent + radius);
  for (uint32_t f : d.added_faces)
    for (uint32_t g : others) {
      if (f == g) continue;
      // Added faces among themselves are built consistent; count each pair once.
      const bool g_added = std::find(d.added_faces.begin(), d.added_faces.end(), g) != d.added_faces.end();
      if (g_added && g < f) continue;
      n += gravifix::faces_intersect_improperly(m.positions.data(), &m.triangles[3 * std::size_t{f}],
                                                &m.triangles[3 * std::size_t{g}]);
    }
  return n;
}

ScanSampleOptions sample_options(uint32_t holes, uint64_t seed = 3) {
  ScanSampleOptions o;
  o.rows = 40;
  o.cols = 80;
  o.holes = holes;
  o.defects = false;
  o.seed = seed;
  return o;
}

std::vector<uint8_t> color_of(const IndexedMesh& m, uint32_t v) {
  return {m.colors.begin() + 4 * static_cast<std::ptrdiff_t>(v), m.colors.begin() + 4 * static_cast<std::ptrdiff_t>(v) + 4};
}

// What each kind must have done, beyond the counts.
void check_kind(const IndexedMesh& before, const IndexedMesh& after, const InjectionReport& r, const InjectedDefect& d) {
  INFO(defect_kind_name(d.kind) << " variant " << d.variant << ": " << d.description);
  const std::size_t nv = after.vertex_count();
  auto tri = [&](uint32_t f) { return &after.triangles[3 * std::size_t{f}]; };
  auto orig_tri = [&](uint32_t f) { return &before.triangles[3 * std::size_t{f}]; };
  auto p = [&](uint32_t v) { return &after.positions[3 * std::size_t{v}]; };
  // New vertices copy the colour of an original vertex the defect uses.
  std::set<std::vector<uint8_t>> nearby;
  for (uint32_t f : d.original_faces)
    for (int c = 0; c < 3; ++c) nearby.insert(color_of(before, orig_tri(f)[c]));
  for (uint32_t v : d.added_vertices) CHECK(nearby.count(color_of(after, v)) == 1);
  const double h = r.mean_edge;
  switch (d.kind) {
    case DefectKind::crack: {
      REQUIRE(d.added_vertices.size() == 3);
      for (uint32_t v : d.added_vertices) {
        std::size_t twins = 0;
        for (uint32_t w = 0; w < nv; ++w)
          twins += w != v && same_double(p(v)[0], p(w)[0]) && same_double(p(v)[1], p(w)[1]) &&
                   same_double(p(v)[2], p(w)[2]);
        CHECK(twins == 1);
      }
      CHECK(d.added_faces.empty());
      CHECK(d.changed_faces.size() >= 4);
      for (uint32_t f : d.changed_faces) {
        bool uses_copy = false;
        for (int c = 0; c < 3; ++c)
          uses_copy = uses_copy || std::count(d.added_vertices.begin(), d.added_vertices.end(), tri(f)[c]) > 0;
        CHECK(uses_copy);
      }
      break;
    }
    case DefectKind::duplicate_face: {
      REQUIRE(d.added_faces.size() == 1);
      const uint32_t* t = tri(d.added_faces[0]);
      std::size_t same = 0, reversed = 0;
      for (uint32_t f = 0; f < after.face_count(); ++f) {
        if (f == d.added_faces[0]) continue;
        const uint32_t* u = tri(f);
        for (int s = 0; s < 3; ++s) {
          same += u[s] == t[0] && u[(s + 1) % 3] == t[1] && u[(s + 2) % 3] == t[2];
          reversed += u[s] == t[0] && u[(s + 1) % 3] == t[2] && u[(s + 2) % 3] == t[1];
        }
      }
      CHECK(same == (d.variant == 0 ? 1u : 0u));
      CHECK(reversed == (d.variant == 1 ? 1u : 0u));
      break;
    }
    case DefectKind::zero_area_face: {
      REQUIRE(d.added_faces.size() == 2);
      const uint32_t* t = tri(d.added_faces.back());
      CHECK_FALSE(repeated(t));
      CHECK(gravifix::exact::collinear3d(p(t[0]), p(t[1]), p(t[2])));
      for (int c = 0; c < 3; ++c) {  // three distinct points
        const double* a = p(t[c]);
        const double* b = p(t[(c + 1) % 3]);
        CHECK((a[0] != b[0] || a[1] != b[1] || a[2] != b[2]));
      }
      // On a float mesh, the new point is a float too when its edge's ends are (written as float,
      // nothing moves).
      for (int k = 0; k < 3; ++k)
        if (is_float(p(t[0])[k]) && is_float(p(t[1])[k])) CHECK(is_float(p(t[2])[k]));
      CHECK_FALSE(gravifix::exact::collinear3d(p(tri(d.added_faces[0])[0]), p(tri(d.added_faces[0])[1]),
                                               p(tri(d.added_faces[0])[2])));
      break;
    }
    case DefectKind::repeated_index_face:
      REQUIRE(d.added_faces.size() == 1);
      CHECK(repeated(tri(d.added_faces[0])));
      break;
    case DefectKind::piercing_triangle:
      REQUIRE(d.added_faces.size() == 1);
      CHECK(improper_pairs(after, d, 2 * h) >= 1);
      break;
    case DefectKind::fin:
    case DefectKind::bow_tie:
    case DefectKind::floating_island:
    case DefectKind::overlapping_layer:
      CHECK(improper_pairs(after, d, 2 * h) == 0);
      if (d.kind == DefectKind::bow_tie) {
        // Touches the surface at the site vertex only.
        std::set<uint32_t> originals;
        for (uint32_t f : d.added_faces)
          for (int c = 0; c < 3; ++c)
            if (std::count(d.added_vertices.begin(), d.added_vertices.end(), tri(f)[c]) == 0) originals.insert(tri(f)[c]);
        CHECK(originals == std::set<uint32_t>{r.vertex_map[d.site_vertex]});
      }
      if (d.kind == DefectKind::floating_island || d.kind == DefectKind::overlapping_layer)
        for (uint32_t f : d.added_faces)
          for (int c = 0; c < 3; ++c)
            CHECK(std::count(d.added_vertices.begin(), d.added_vertices.end(), tri(f)[c]) == 1);
      break;
    case DefectKind::flipped_patch: {
      CHECK(d.added_faces.empty());
      REQUIRE(d.changed_faces.size() >= 3);
      for (uint32_t f : d.changed_faces) {
        const auto it = std::find(r.face_map.begin(), r.face_map.end(), f);
        REQUIRE(it != r.face_map.end());
        const uint32_t* o = orig_tri(static_cast<uint32_t>(it - r.face_map.begin()));
        const uint32_t* t = tri(f);
        CHECK(t[0] == r.vertex_map[o[0]]);
        CHECK(t[1] == r.vertex_map[o[2]]);
        CHECK(t[2] == r.vertex_map[o[1]]);
      }
      break;
    }
    case DefectKind::nan_vertex:
      REQUIRE(d.added_vertices.size() == 1);
      for (int k = 0; k < 3; ++k) CHECK(std::isnan(p(d.added_vertices[0])[k]));
      CHECK(d.added_faces.size() == 2);
      CHECK(d.changed_faces.size() == 1);
      break;
    case DefectKind::out_of_range_index:
      REQUIRE(d.added_faces.size() == 1);
      CHECK(tri(d.added_faces[0])[2] == (d.variant == 0 ? static_cast<uint32_t>(nv) : UINT32_MAX));
      break;
    case DefectKind::native_hole:
      CHECK(d.added_faces.empty());
      CHECK(d.removed_faces.size() >= 6);
      CHECK(static_cast<int64_t>(d.removed_faces.size()) == -d.effect.faces);
      break;
  }
}

}  // namespace

TEST_CASE("injector: deterministic for the same seed", "[injector]") {
  const IndexedMesh clean = gravifix::make_scan_sample(sample_options(2));
  IndexedMesh a = clean, b = clean, c = clean;
  const InjectionReport ra = inject_defects(a, InjectionOptions::all(1, 11));
  const InjectionReport rb = inject_defects(b, InjectionOptions::all(1, 11));
  const InjectionReport rc = inject_defects(c, InjectionOptions::all(1, 12));
  REQUIRE(a.positions.size() == b.positions.size());
  CHECK(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(double)) == 0);  // NaN too
  CHECK(a.triangles == b.triangles);
  CHECK(a.colors == b.colors);
  REQUIRE(ra.defects.size() == rb.defects.size());
  for (std::size_t i = 0; i < ra.defects.size(); ++i) {
    CHECK(ra.defects[i].kind == rb.defects[i].kind);
    CHECK(ra.defects[i].site_vertex == rb.defects[i].site_vertex);
    CHECK(ra.defects[i].added_faces == rb.defects[i].added_faces);
    CHECK(ra.defects[i].original_faces == rb.defects[i].original_faces);
  }
  CHECK(ra.face_map == rb.face_map);
  // Another seed, other sites.
  std::size_t same_sites = 0;
  for (std::size_t i = 0; i < std::min(ra.defects.size(), rc.defects.size()); ++i)
    same_sites += ra.defects[i].site_vertex == rc.defects[i].site_vertex;
  CHECK(same_sites < ra.defects.size() / 2);
  CHECK(a.triangles != c.triangles);
}

TEST_CASE("injector: each kind alone changes exactly what it reports", "[injector]") {
  const uint32_t holes = GENERATE(0u, 2u);
  const uint32_t n = GENERATE(1u, 2u);
  const IndexedMesh clean = gravifix::make_scan_sample(sample_options(holes));
  for (DefectKind kind : all_defect_kinds()) {
    INFO("kind " << defect_kind_name(kind) << ", holes " << holes << ", count " << n);
    IndexedMesh m = clean;
    const InjectionReport r = inject_defects(m, InjectionOptions::only(kind, n, 5));
    REQUIRE(r.placed_count(kind) == n);
    REQUIRE(r.all_placed());
    REQUIRE(r.defects.size() == n);
    check_consistent(m, r);
    check_effect(clean, m, r);
    check_far_faces_unchanged(clean, m, r, 1.5 * r.mean_edge);
    for (const InjectedDefect& d : r.defects) {
      CHECK(d.kind == kind);
      CHECK_FALSE(d.description.empty());
      CHECK(std::is_sorted(d.original_faces.begin(), d.original_faces.end()));
      CHECK_FALSE(d.original_faces.empty());
      CHECK(d.extent > 0);
      CHECK(d.extent < 4 * r.mean_edge);
      check_kind(clean, m, r, d);
    }
    if (n == 2 && (kind == DefectKind::duplicate_face || kind == DefectKind::out_of_range_index))
      CHECK(r.defects[0].variant != r.defects[1].variant);  // both variants
  }
}

TEST_CASE("injector: the expected effects are the documented ones", "[injector]") {
  // The counts the issue names, on a clean closed sample.
  const IndexedMesh clean = gravifix::make_scan_sample(sample_options(0));
  auto effect_of = [&](DefectKind kind) {
    IndexedMesh m = clean;
    const InjectionReport r = inject_defects(m, InjectionOptions::only(kind));
    REQUIRE(r.defects.size() == 1);
    return r.defects[0].effect;
  };
  CHECK(effect_of(DefectKind::duplicate_face).duplicate_faces == 1);
  CHECK(effect_of(DefectKind::fin).nonmanifold_edges == 1);
  CHECK(effect_of(DefectKind::bow_tie).nonmanifold_vertices == 1);
  CHECK(effect_of(DefectKind::native_hole).boundary_loops == 1);
  CHECK(effect_of(DefectKind::crack).boundary_loops == 1);
  CHECK(effect_of(DefectKind::crack).duplicate_vertices == 3);
  CHECK(effect_of(DefectKind::zero_area_face).degenerate_faces == 1);
  CHECK(effect_of(DefectKind::zero_area_face).repeated_index_faces == 0);
  CHECK(effect_of(DefectKind::repeated_index_face).repeated_index_faces == 1);
  CHECK(effect_of(DefectKind::piercing_triangle).intersecting_defects == 1);
  CHECK(effect_of(DefectKind::floating_island).shells == 1);
  CHECK(effect_of(DefectKind::overlapping_layer).shells == 1);
  CHECK(effect_of(DefectKind::flipped_patch).inconsistent_edges >= 6);
  CHECK(effect_of(DefectKind::nan_vertex).invalid_vertices == 1);
  CHECK(effect_of(DefectKind::out_of_range_index).out_of_range_faces == 1);
}

TEST_CASE("injector: all kinds together keep the mesh consistent", "[injector]") {
  ScanSampleOptions o = sample_options(2, 9);
  const uint32_t n = GENERATE(1u, 2u);
  o.rows = n == 1 ? 60 : 90;
  o.cols = 2 * o.rows;
  const IndexedMesh clean = gravifix::make_scan_sample(o);
  IndexedMesh m = clean;
  const InjectionReport r = inject_defects(m, InjectionOptions::all(n, 21));
  INFO("placed " << r.defects.size() << " of " << n * kDefectKindCount);
  REQUIRE(r.all_placed());
  check_consistent(m, r);
  check_effect(clean, m, r);
  check_far_faces_unchanged(clean, m, r, 1.5 * r.mean_edge);
  for (const InjectedDefect& d : r.defects) check_kind(clean, m, r, d);
  // Sites keep their distance, and no defect's neighbourhood overlaps another's.
  for (std::size_t i = 0; i < r.defects.size(); ++i)
    for (std::size_t j = i + 1; j < r.defects.size(); ++j) {
      const auto& a = r.defects[i].center;
      const auto& b = r.defects[j].center;
      const double dist = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      CHECK(dist >= r.min_spacing);
      std::vector<uint32_t> common;
      std::set_intersection(r.defects[i].original_faces.begin(), r.defects[i].original_faces.end(),
                            r.defects[j].original_faces.begin(), r.defects[j].original_faces.end(),
                            std::back_inserter(common));
      CHECK(common.empty());
    }
  // Cross-check with the project's diagnosis (the in-memory mesh has out-of-range faces: drop them).
  IndexedMesh dropped = m;
  drop_out_of_range_faces(dropped);
  const auto before = gravifix::diagnose_mesh(clean);
  const auto after = gravifix::diagnose_mesh(dropped);
  const ExpectedEffect e = r.total_effect();
  auto delta = [](uint64_t x, uint64_t y) { return static_cast<int64_t>(y) - static_cast<int64_t>(x); };
  CHECK(delta(before.faces, after.faces) == e.faces);
  CHECK(delta(before.vertices, after.vertices) == e.vertices);
  CHECK(delta(before.shells, after.shells) == e.shells);
  CHECK(delta(before.boundary_edges, after.boundary_edges) == e.boundary_edges);
  CHECK(delta(before.boundary_loops, after.boundary_loops) == e.boundary_loops);
  CHECK(delta(before.nonmanifold_edges, after.nonmanifold_edges) == e.nonmanifold_edges);
  CHECK(delta(before.nonmanifold_vertices, after.nonmanifold_vertices) == e.nonmanifold_vertices);
  CHECK(delta(before.inconsistent_edges, after.inconsistent_edges) == e.inconsistent_edges);
  CHECK(delta(before.degenerate_faces, after.degenerate_faces) == e.degenerate_faces);
  CHECK(delta(before.repeated_index_faces, after.repeated_index_faces) == e.repeated_index_faces);
  CHECK(delta(before.duplicate_vertices, after.duplicate_vertices) == e.duplicate_vertices);
  CHECK(delta(before.duplicate_faces, after.duplicate_faces) == e.duplicate_faces);
  CHECK(delta(before.unreferenced_vertices, after.unreferenced_vertices) == e.unreferenced_vertices);
  CHECK(delta(before.invalid_vertices, after.invalid_vertices) == e.invalid_vertices);
  CHECK(after.euler_characteristic - before.euler_characteristic == e.euler_characteristic);
}

TEST_CASE("injector: sites avoid the sample's own defects and holes", "[injector]") {
  ScanSampleOptions o = sample_options(3, 4);
  o.rows = 60;
  o.cols = 120;
  o.defects = true;
  const IndexedMesh clean = gravifix::make_scan_sample(o);
  IndexedMesh m = clean;
  const InjectionReport r = inject_defects(m, InjectionOptions::all(1, 8));
  REQUIRE(r.all_placed());
  check_consistent(m, r);
  check_effect(clean, m, r);  // additive: nothing of ours touches what was already broken
  check_far_faces_unchanged(clean, m, r, 1.5 * r.mean_edge);
}

TEST_CASE("injector: native holes can keep their inner vertices", "[injector]") {
  const IndexedMesh clean = gravifix::make_scan_sample(sample_options(0));
  IndexedMesh m = clean;
  InjectionOptions opt = InjectionOptions::only(DefectKind::native_hole, 2, 3);
  opt.remove_orphaned_vertices = false;
  const InjectionReport r = inject_defects(m, opt);
  REQUIRE(r.all_placed());
  CHECK(m.vertex_count() == clean.vertex_count());
  for (uint32_t v = 0; v < clean.vertex_count(); ++v) REQUIRE(r.vertex_map[v] == v);
  CHECK(r.total_effect().unreferenced_vertices > 0);
  CHECK(r.total_effect().vertices == 0);
  check_effect(clean, m, r);
  check_far_faces_unchanged(clean, m, r, 1.5 * r.mean_edge);
}

TEST_CASE("injector: nothing requested changes nothing", "[injector]") {
  const IndexedMesh clean = gravifix::make_scan_sample(sample_options(2));
  IndexedMesh m = clean;
  const InjectionReport r = inject_defects(m, InjectionOptions{});
  CHECK(r.defects.empty());
  CHECK(m.positions == clean.positions);
  CHECK(m.triangles == clean.triangles);
  CHECK(m.colors == clean.colors);
  for (uint32_t f = 0; f < clean.face_count(); ++f) REQUIRE(r.face_map[f] == f);
  const auto near = near_defect_faces(clean, r, 10.0);
  CHECK(std::count(near.begin(), near.end(), 1) == 0);
}

TEST_CASE("injector: near_defect_faces marks a small neighbourhood of each defect", "[injector]") {
  const IndexedMesh clean = gravifix::make_scan_sample(sample_options(0));
  IndexedMesh m = clean;
  const InjectionReport r = inject_defects(m, InjectionOptions::only(DefectKind::fin, 1, 2));
  REQUIRE(r.defects.size() == 1);
  const auto small = near_defect_faces(clean, r, 0.0);
  const auto large = near_defect_faces(clean, r, 5 * r.mean_edge);
  for (uint32_t f : r.defects[0].original_faces) CHECK(small[f] == 1);
  const auto n_small = std::count(small.begin(), small.end(), 1);
  const auto n_large = std::count(large.begin(), large.end(), 1);
  CHECK(n_small >= static_cast<std::ptrdiff_t>(r.defects[0].original_faces.size()));
  CHECK(n_large > n_small);
  CHECK(n_large < static_cast<std::ptrdiff_t>(clean.face_count() / 10));
  for (std::size_t f = 0; f < small.size(); ++f)
    if (small[f]) CHECK(large[f]);
}

TEST_CASE("injector: the mesh keeps face flags and quality in step", "[injector]") {
  IndexedMesh clean = gravifix::make_scan_sample(sample_options(2));
  clean.quality.assign(clean.vertex_count(), 0.5f);
  clean.face_flags.assign(clean.face_count(), 0);
  IndexedMesh m = clean;
  const InjectionReport r = inject_defects(m, InjectionOptions::all(1, 4));
  REQUIRE(r.all_placed());
  CHECK(m.quality.size() == m.vertex_count());
  CHECK(m.face_flags.size() == m.face_count());
  CHECK(std::all_of(m.quality.begin(), m.quality.end(), [](float q) { return q == 0.5f; }));
}
