// clean_mesh, checked from the outside: every result is re-diagnosed here with diagnose_mesh and
// find_self_intersections (not trusted from log.output), native holes are compared BY COORDINATES
// with the input before any defect was injected, faces far from every defect must come out bit for
// bit, and every output vertex must carry the position and colour of the input vertex it claims
// to come from (CleanResult::original_vertex).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "clean_checks.hpp"
#include "sample/defect_injector.hpp"
#include "test_meshes.hpp"
#include "shared_data.hpp"
#include "test_util.hpp"
#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/status_string.hpp"
#include "mesh/triangle_intersection.hpp"
#include "stream/ply_reader.hpp"

using gravifix::CleanResult;
using gravifix::IndexedMesh;
using gravifix::MeshDiagnosis;
using namespace gravifix::inject;
using gftest::check_independently_clean;

namespace {

using Coord = std::array<double, 3>;
using CoordEdge = std::pair<Coord, Coord>;
using CoordFace = std::array<Coord, 3>;

Coord coord(const IndexedMesh& m, uint32_t v) {
  const double* p = &m.positions[3 * std::size_t{v}];
  return {p[0] + 0.0, p[1] + 0.0, p[2] + 0.0};  // + 0.0: -0 and +0 are the same point
}

CoordEdge coord_edge(const Coord& a, const Coord& b) { return a < b ? CoordEdge{a, b} : CoordEdge{b, a}; }

bool usable_face(const IndexedMesh& m, std::size_t f) {
  const uint32_t* t = &m.triangles[3 * f];
  const std::size_t nv = m.vertex_count();
  return t[0] < nv && t[1] < nv && t[2] < nv && t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
}

/// Boundary edges (used by exactly one face, by index) as coordinate pairs. Faces with `skip[f]`
/// set, out-of-range or repeated indices are ignored.
std::set<CoordEdge> boundary_edges_by_coords(const IndexedMesh& m, const std::vector<uint8_t>* skip = nullptr) {
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    if ((skip && (*skip)[f]) || !usable_face(m, f)) continue;
    const uint32_t* t = &m.triangles[3 * f];
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::set<CoordEdge> out;
  for (const auto& [e, n] : uses)
    if (n == 1) out.insert(coord_edge(coord(m, e.first), coord(m, e.second)));
  return out;
}

CoordFace sorted_face(const IndexedMesh& m, std::size_t f) {
  CoordFace c = {coord(m, m.triangles[3 * f]), coord(m, m.triangles[3 * f + 1]), coord(m, m.triangles[3 * f + 2])};
  std::sort(c.begin(), c.end());
  return c;
}

/// The face's corners rotated so the smallest comes first: equal for the same face with the same winding.
CoordFace oriented_face(const IndexedMesh& m, std::size_t f) {
  CoordFace c = {coord(m, m.triangles[3 * f]), coord(m, m.triangles[3 * f + 1]), coord(m, m.triangles[3 * f + 2])};
  std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
  return c;
}

std::set<CoordFace> sorted_faces(const IndexedMesh& m) {
  std::set<CoordFace> s;
  for (std::size_t f = 0; f < m.face_count(); ++f) s.insert(sorted_face(m, f));
  return s;
}

std::set<CoordFace> oriented_faces(const IndexedMesh& m) {
  std::set<CoordFace> s;
  for (std::size_t f = 0; f < m.face_count(); ++f) s.insert(oriented_face(m, f));
  return s;
}

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& x : items) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "(none)" : s;
}


using gftest::same_bits;

/// Every output vertex has the position (bit for bit), colour and quality of the input vertex
/// named by original_vertex.
void check_provenance(const IndexedMesh& in, const CleanResult& r) {
  const IndexedMesh& out = r.mesh;
  const std::size_t nv = out.vertex_count();
  REQUIRE(r.original_vertex.size() == nv);
  CHECK(out.has_colors() == in.has_colors());
  if (in.has_colors()) REQUIRE(out.colors.size() == 4 * nv);
  if (!in.quality.empty()) REQUIRE(out.quality.size() == nv);
  std::size_t bad_index = 0, bad_position = 0, bad_colour = 0, bad_quality = 0;
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t o = r.original_vertex[v];
    if (o == gravifix::kNoVertex) continue;  // a new vertex: nothing to compare with
    if (o >= in.vertex_count()) {
      ++bad_index;
      continue;
    }
    for (int k = 0; k < 3; ++k)
      bad_position += !same_bits(out.positions[3 * std::size_t{v} + k], in.positions[3 * std::size_t{o} + k]);
    if (in.has_colors())
      for (int k = 0; k < 4; ++k) bad_colour += out.colors[4 * std::size_t{v} + k] != in.colors[4 * std::size_t{o} + k];
    if (!in.quality.empty()) bad_quality += !same_bits(out.quality[v], in.quality[o]);
  }
  CHECK(bad_index == 0);
  CHECK(bad_position == 0);
  CHECK(bad_colour == 0);
  CHECK(bad_quality == 0);
}

gravifix::ScanSampleOptions sample_options(uint32_t holes, uint32_t rows, uint64_t seed) {
  gravifix::ScanSampleOptions o;
  o.rows = rows;
  o.cols = 2 * rows;
  o.holes = holes;
  o.defects = false;
  o.seed = seed;
  return o;
}

/// Injects `opt` into a clean sample with `holes` native holes, cleans, and checks everything the
/// issue asks for.
void check_clean_of_injected(uint32_t holes, uint32_t rows, uint64_t sample_seed, const InjectionOptions& opt) {
  const IndexedMesh sample = gravifix::make_scan_sample(sample_options(holes, rows, sample_seed));
  const MeshDiagnosis sample_d = gravifix::diagnose_mesh(sample);
  REQUIRE(sample_d.boundary_loops == holes);
  REQUIRE(sample_d.shells == 1);
  IndexedMesh input = sample;
  const InjectionReport report = inject_defects(input, opt);
  REQUIRE(report.all_placed());
  std::string what;
  for (const InjectedDefect& d : report.defects) what += std::string(defect_kind_name(d.kind)) + ": " + d.description + "; ";
  INFO("injected " << what);

  // The native boundary: the sample's holes plus those the injector cut (faces removed from the
  // sample, compared by coordinates so the injector's renumbering does not matter).
  std::vector<uint8_t> cut(sample.face_count(), 0);
  for (const InjectedDefect& d : report.defects)
    if (d.kind == DefectKind::native_hole)
      for (uint32_t f : d.removed_faces) cut[f] = 1;
  const std::set<CoordEdge> native = boundary_edges_by_coords(sample, &cut);
  const uint64_t native_loops = holes + report.placed_count(DefectKind::native_hole);
  REQUIRE(native.size() >= boundary_edges_by_coords(sample).size());

  const CleanResult r = gravifix::clean_mesh(input);
  INFO("remaining: " << joined(r.log.remaining));
  CHECK(r.log.success);
  CHECK(r.log.remaining.empty());
  check_independently_clean(r.mesh);
  check_provenance(input, r);

  // No native hole filled or changed: the same boundary edges by coordinates, the same loop count.
  const MeshDiagnosis out_d = gravifix::diagnose_mesh(r.mesh);
  const std::set<CoordEdge> out_boundary = boundary_edges_by_coords(r.mesh);
  std::size_t lost = 0;
  for (const CoordEdge& e : native) lost += out_boundary.count(e) == 0;
  CHECK(lost == 0);
  CHECK(out_boundary.size() == native.size());  // and no new boundary edge
  CHECK(out_d.boundary_loops == native_loops);
  CHECK(r.log.native_edges_missing == 0);

  // Faces far from every defect are kept bit for bit, with their winding.
  const std::vector<uint8_t> near = near_defect_faces(sample, report, 3 * report.mean_edge);
  REQUIRE(near.size() == sample.face_count());
  const std::set<CoordFace> out_sorted = sorted_faces(r.mesh);
  const std::set<CoordFace> out_oriented = oriented_faces(r.mesh);
  std::size_t far = 0, missing = 0, reoriented = 0;
  for (std::size_t f = 0; f < sample.face_count(); ++f) {
    if (near[f]) continue;
    ++far;
    if (!out_sorted.count(sorted_face(sample, f))) ++missing;
    else if (!out_oriented.count(oriented_face(sample, f))) ++reoriented;
  }
  CHECK(far > sample.face_count() / 2);
  CHECK(missing == 0);
  CHECK(reoriented == 0);
  // Faces made by filling are marked, and only a few exist (they patch defect sites, not holes).
  std::size_t filled = 0;
  for (uint8_t fl : r.mesh.face_flags) filled += fl & 1;
  CHECK(filled == r.log.filled_faces);
  CHECK(filled <= 2 * (sample.face_count() - far));
}

// ---- Small meshes built in code ------------------------------------------------------------------

/// A closed box over the integer grid on the surface of [0,n]^3 (n >= 2), outward-facing, every
/// face split along the c00-c11 diagonal of its cell. Coordinates are scaled by `scale`.
struct Box {
  IndexedMesh mesh;
  std::map<std::array<int, 3>, uint32_t> id;
  uint32_t at(int x, int y, int z) const { return id.at({x, y, z}); }
};

Box make_box(int n, double scale = 1) {
  Box b;
  auto vertex = [&](std::array<int, 3> c) {
    auto it = b.id.find(c);
    if (it != b.id.end()) return it->second;
    const uint32_t v = static_cast<uint32_t>(b.mesh.vertex_count());
    for (int k = 0; k < 3; ++k) b.mesh.positions.push_back(scale * c[k]);
    b.id.emplace(c, v);
    return v;
  };
  for (int a = 0; a < 3; ++a)
    for (int side : {0, n}) {
      const int u = (a + 1) % 3, w = (a + 2) % 3;
      for (int p = 0; p < n; ++p)
        for (int q = 0; q < n; ++q) {
          auto corner = [&](int du, int dw) {
            std::array<int, 3> c{};
            c[a] = side;
            c[u] = p + du;
            c[w] = q + dw;
            return vertex(c);
          };
          const uint32_t c00 = corner(0, 0), c10 = corner(1, 0), c11 = corner(1, 1), c01 = corner(0, 1);
          // (e_u x e_w) = e_a: c00 c10 c11 c01 runs counter-clockwise seen from +a.
          if (side == n) {
            b.mesh.triangles.insert(b.mesh.triangles.end(), {c00, c10, c11, c00, c11, c01});
          } else {
            b.mesh.triangles.insert(b.mesh.triangles.end(), {c00, c11, c10, c00, c01, c11});
          }
        }
    }
  return b;
}

void set_position(IndexedMesh& m, uint32_t v, double x, double y, double z) {
  m.positions[3 * std::size_t{v}] = x;
  m.positions[3 * std::size_t{v} + 1] = y;
  m.positions[3 * std::size_t{v} + 2] = z;
}

/// The face with exactly these corners (any order and winding), or -1.
int64_t find_face(const IndexedMesh& m, uint32_t a, uint32_t b, uint32_t c) {
  std::array<uint32_t, 3> want = {a, b, c};
  std::sort(want.begin(), want.end());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    std::array<uint32_t, 3> t = {m.triangles[3 * f], m.triangles[3 * f + 1], m.triangles[3 * f + 2]};
    std::sort(t.begin(), t.end());
    if (t == want) return static_cast<int64_t>(f);
  }
  return -1;
}

bool improper(const IndexedMesh& m, int64_t f, int64_t g) {
  REQUIRE(f >= 0);
  REQUIRE(g >= 0);
  return gravifix::faces_intersect_improperly(m.positions.data(), &m.triangles[3 * std::size_t(f)],
                                              &m.triangles[3 * std::size_t(g)]);
}

/// Cleans a box whose top was pushed onto its bottom and checks the repair: intersection-free by
/// the exact test, one closed clean shell, and the four side walls untouched.
void check_box_repair(const IndexedMesh& input, int n) {
  const auto pairs_in = gravifix::find_self_intersections(input).pairs;
  REQUIRE_FALSE(pairs_in.empty());
  const CleanResult r = gravifix::clean_mesh(input);
  INFO("remaining: " << joined(r.log.remaining));
  CHECK(r.log.input_intersecting_pairs == pairs_in.size());
  CHECK(gravifix::find_self_intersections(r.mesh).pairs.empty());
  CHECK(r.log.output_intersecting_pairs == 0);
  CHECK(r.log.success);
  check_independently_clean(r.mesh);
  CHECK(gravifix::diagnose_mesh(r.mesh).boundary_edges == 0);  // closed in, closed out
  check_provenance(input, r);
  // The side walls (x or y at 0 or n) are far from the damage: kept as they were.
  const std::set<CoordFace> out = oriented_faces(r.mesh);
  std::size_t walls = 0, missing = 0;
  for (std::size_t f = 0; f < input.face_count(); ++f) {
    bool wall = false;
    for (int axis = 0; axis < 2; ++axis) {
      const double c0 = input.positions[3 * std::size_t{input.triangles[3 * f]} + axis];
      const double c1 = input.positions[3 * std::size_t{input.triangles[3 * f + 1]} + axis];
      const double c2 = input.positions[3 * std::size_t{input.triangles[3 * f + 2]} + axis];
      wall |= c0 == c1 && c1 == c2 && (c0 == 0 || c0 == n);
    }
    if (!wall) continue;
    ++walls;
    missing += out.count(oriented_face(input, f)) == 0;
  }
  CHECK(walls == 4 * 2 * std::size_t(n) * std::size_t(n));
  CHECK(missing == 0);
}

void check_unchanged(const IndexedMesh& input) {
  REQUIRE(gravifix::find_self_intersections(input).pairs.empty());
  const CleanResult r = gravifix::clean_mesh(input);
  INFO("remaining: " << joined(r.log.remaining));
  CHECK(r.log.success);
  CHECK(r.log.input_intersecting_pairs == 0);
  CHECK(r.log.created_holes_filled == 0);
  CHECK(r.log.filled_faces == 0);
  // Same faces in the same order, same vertices in the same order, bit for bit.
  CHECK(r.mesh.triangles == input.triangles);
  REQUIRE(r.mesh.positions.size() == input.positions.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < input.positions.size(); ++i) differ += !same_bits(r.mesh.positions[i], input.positions[i]);
  CHECK(differ == 0);
  CHECK(std::count(r.mesh.face_flags.begin(), r.mesh.face_flags.end(), 0) ==
        static_cast<std::ptrdiff_t>(input.face_count()));
  check_provenance(input, r);
}

bool shared_data_present() { return gftest::shared_folder_present(); }

/// A flat n x n grid of unit quads in z = 0, two triangles each.
IndexedMesh unit_grid(uint32_t n) {
  IndexedMesh m;
  for (uint32_t j = 0; j <= n; ++j)
    for (uint32_t i = 0; i <= n; ++i) m.positions.insert(m.positions.end(), {double(i), double(j), 0.0});
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      m.triangles.insert(m.triangles.end(), {a, b, c, a, c, d});
    }
  return m;
}

}  // namespace


// ---- 1. Injected defects on a clean sample with native holes -------------------------------------

TEST_CASE("clean: each injected defect kind alone is repaired, native holes and far faces kept", "[clean]") {
  for (DefectKind kind : all_defect_kinds()) {
    DYNAMIC_SECTION("kind " << defect_kind_name(kind)) {
      INFO("kind " << defect_kind_name(kind));
      check_clean_of_injected(2, 40, 3, InjectionOptions::only(kind, 2, 5));
    }
  }
}

TEST_CASE("clean: every defect kind together is repaired, native holes and far faces kept", "[clean]") {
  const uint64_t seed = GENERATE(11u, 23u);
  INFO("injection seed " << seed);
  check_clean_of_injected(3, 60, 4, InjectionOptions::all(1, seed));
}

TEST_CASE("clean: later iterations re-check only what changed, with the result of re-checking everything", "[clean]") {
  // The loop's iterations after the first look only at the vertices the previous one touched
  // (CleanOptions::local_rechecks). Same output, bit for bit, as whole-mesh checks, on inputs
  // whose loops run several iterations and leave holes open.
  std::vector<std::pair<std::string, IndexedMesh>> inputs;
  for (uint64_t seed : {11u, 23u, 37u, 41u}) {
    IndexedMesh m = gravifix::make_scan_sample(sample_options(3, 60, 4));
    REQUIRE(inject_defects(m, InjectionOptions::all(2, seed)).all_placed());
    inputs.push_back({"all kinds, seed " + std::to_string(seed), std::move(m)});
  }
  {
    gravifix::ScanSampleOptions o = sample_options(3, 40, 2);
    o.defects = true;
    inputs.push_back({"sample defects", gravifix::make_scan_sample(o)});
  }
  // A bumpy sheet with folds, fins and holes, from the fold-heavy fuzz generator of the probes
  // (generated, ours): its second iteration removes the faces a first patch met.
  inputs.push_back({"folded sheet", gravifix::read_ply(std::string(GRAVIFIX_TEST_DATA) + "/folded_sheet.ply").mesh});
  if (shared_data_present())
    for (const char* rel : {"stanford_bunny/reconstruction/bun_zipper_res3.ply",
                            "stanford_bunny/reconstruction/bun_zipper_res4.ply", "meshlab_sample/Laurana50k.ply"})
      inputs.push_back({rel, gravifix::read_ply(std::string(GRAVIFIX_SHARED_DATA) + "/" + rel).mesh});
  std::size_t later_iterations_with_work = 0;
  for (const auto& [name, input] : inputs) {
    INFO(name);
    gravifix::CleanOptions whole;
    whole.local_rechecks = false;
    const CleanResult a = gravifix::clean_mesh(input);
    const CleanResult b = gravifix::clean_mesh(input, whole);
    CHECK(a.mesh.triangles == b.mesh.triangles);
    CHECK(a.mesh.positions == b.mesh.positions);
    CHECK(a.mesh.colors == b.mesh.colors);
    CHECK(a.mesh.face_flags == b.mesh.face_flags);
    CHECK(a.log.iterations.size() == b.log.iterations.size());
    CHECK(a.log.created_holes_filled == b.log.created_holes_filled);
    CHECK(a.log.remaining == b.log.remaining);
    for (std::size_t i = 1; i < a.log.iterations.size(); ++i)
      later_iterations_with_work += a.log.iterations[i].faces_removed > 0;
  }
  CHECK(later_iterations_with_work > 0);  // the local path was exercised
}

TEST_CASE("clean: the sample's own defects are repaired and its native holes kept", "[clean]") {
  gravifix::ScanSampleOptions o = sample_options(3, 40, 2);
  const IndexedMesh clean_sample = gravifix::make_scan_sample(o);
  o.defects = true;
  const IndexedMesh input = gravifix::make_scan_sample(o);
  const CleanResult r = gravifix::clean_mesh(input);
  INFO("remaining: " << joined(r.log.remaining));
  CHECK(r.log.success);
  check_independently_clean(r.mesh);
  check_provenance(input, r);
  const std::set<CoordEdge> native = boundary_edges_by_coords(clean_sample);
  const std::set<CoordEdge> out = boundary_edges_by_coords(r.mesh);
  std::size_t lost = 0;
  for (const CoordEdge& e : native) lost += out.count(e) == 0;
  CHECK(lost == 0);
  CHECK(gravifix::diagnose_mesh(r.mesh).boundary_loops == 3);
}

TEST_CASE("clean: a clean sample with native holes comes out unchanged", "[clean]") {
  check_unchanged(gravifix::make_scan_sample(sample_options(3, 40, 7)));
}

// ---- 2. Exactness edge cases ---------------------------------------------------------------------

TEST_CASE("clean: faces touching at a single point are separated", "[clean]") {
  // A top vertex of the box pushed onto the bottom: the apex of the cone it makes lies exactly in
  // the interior of one bottom face (all coordinates exact in binary).
  const int n = 4;
  Box b = make_box(n);
  set_position(b.mesh, b.at(2, 2, n), 2.25, 2.5, 0);
  const int64_t bottom = find_face(b.mesh, b.at(2, 2, 0), b.at(3, 3, 0), b.at(2, 3, 0));
  const int64_t cone = find_face(b.mesh, b.at(2, 2, n), b.at(3, 2, n), b.at(3, 3, n));
  CHECK(improper(b.mesh, bottom, cone));
  check_box_repair(b.mesh, n);
}

TEST_CASE("clean: an edge lying exactly in another triangle is separated", "[clean]") {
  // Two top vertices joined by a diagonal edge pushed into the interior of one bottom triangle
  // ((3,3) (4,4) (3,4) of the bottom grid): the edge between them lies in that triangle.
  const int n = 8;
  Box b = make_box(n);
  set_position(b.mesh, b.at(3, 3, n), 3.25, 3.5, 0);
  set_position(b.mesh, b.at(4, 4, n), 3.5, 3.75, 0);
  const int64_t bottom = find_face(b.mesh, b.at(3, 3, 0), b.at(4, 4, 0), b.at(3, 4, 0));
  const int64_t on_edge = find_face(b.mesh, b.at(3, 3, n), b.at(4, 3, n), b.at(4, 4, n));
  CHECK(improper(b.mesh, bottom, on_edge));
  check_box_repair(b.mesh, n);
}

TEST_CASE("clean: coplanar overlapping faces are separated", "[clean]") {
  // A whole top triangle pushed flat into a bottom triangle: coplanar, contained, opposite normals.
  const int n = 8;
  Box b = make_box(n);
  set_position(b.mesh, b.at(3, 3, n), 3.125, 3.5, 0);
  set_position(b.mesh, b.at(4, 3, n), 3.375, 3.5, 0);
  set_position(b.mesh, b.at(4, 4, n), 3.375, 3.75, 0);
  const int64_t bottom = find_face(b.mesh, b.at(3, 3, 0), b.at(4, 4, 0), b.at(3, 4, 0));
  const int64_t flat = find_face(b.mesh, b.at(3, 3, n), b.at(4, 3, n), b.at(4, 4, n));
  CHECK(improper(b.mesh, bottom, flat));
  check_box_repair(b.mesh, n);
}

TEST_CASE("clean: a flap stored twice over a face loses to the surface at their non-manifold edge", "[clean]") {
  // As in bun_zipper_res2.ply: a triangle hanging by one interior edge of a grid, stored twice
  // with both windings, lying in the plane over the face beside that edge, which is tilted a
  // little (its far corner raised). Once the copy is dropped the edge has three faces, and the
  // flap continues the far side more flatly than the tilted face does. Keeping the flap dropped
  // the face and left a hole whose outline ran along the flap's two free edges (boundary edges of
  // the de-duplicated input, so native): half native, never filled, and the result was partial.
  IndexedMesh m;
  gftest::append_flat_grid(m, 0.0, 1.0, 6, 6);
  const uint32_t a = 2 * 7 + 2, b = a + 1, c = a + 8;  // cell (2, 2): faces (a, b, c), (a, c, a + 7)
  m.positions[3 * b + 2] = 0.15;
  const uint32_t x = static_cast<uint32_t>(m.vertex_count());
  m.positions.insert(m.positions.end(), {2.6, 2.3, 0.0});
  m.triangles.insert(m.triangles.end(), {a, x, c, a, c, x});
  const CleanResult r = gravifix::clean_mesh(m);
  INFO(gravifix::clean_status(r.log).str());
  CHECK(r.log.success);
  CHECK(r.log.native_edges_missing == 0);
  CHECK(r.log.created_holes_filled == 0);
  CHECK(r.mesh.face_count() == 72);  // the grid, whole
  CHECK(r.mesh.vertex_count() == 49);
  const MeshDiagnosis d = gravifix::diagnose_mesh(r.mesh);
  CHECK(d.boundary_loops == 1);
  CHECK(d.boundary_edges == 24);
  check_independently_clean(r.mesh);
}

TEST_CASE("clean: a tiny native hole whose whole rim is repaired stays open", "[clean]") {
  // One bottom triangle H = (3,3) (4,4) (3,4) is missing: a native hole of 3 edges. Each of the
  // three faces around it is touched at an interior point by the apex of a cone made by pushing a
  // top vertex down, so the repair removes the hole's whole rim. The hole must come back open, with
  // the same 3 edges (this is what happens on meshlab_sample/Laurana50k.ply, see the real scans).
  const int n = 8;
  Box b = make_box(n);
  const int64_t hole = find_face(b.mesh, b.at(3, 3, 0), b.at(4, 4, 0), b.at(3, 4, 0));
  REQUIRE(hole >= 0);
  b.mesh.triangles.erase(b.mesh.triangles.begin() + 3 * hole, b.mesh.triangles.begin() + 3 * hole + 3);
  const std::set<CoordEdge> native = boundary_edges_by_coords(b.mesh);
  REQUIRE(native.size() == 3);
  set_position(b.mesh, b.at(5, 2, n), 3.75, 3.25, 0);  // into (3,3) (4,3) (4,4)
  set_position(b.mesh, b.at(5, 6, n), 3.75, 4.25, 0);  // into (3,4) (4,4) (4,5)
  set_position(b.mesh, b.at(2, 5, n), 2.75, 3.25, 0);  // into (2,3) (3,3) (3,4)
  const int64_t rim[3] = {find_face(b.mesh, b.at(3, 3, 0), b.at(4, 3, 0), b.at(4, 4, 0)),
                          find_face(b.mesh, b.at(3, 4, 0), b.at(4, 4, 0), b.at(4, 5, 0)),
                          find_face(b.mesh, b.at(2, 3, 0), b.at(3, 3, 0), b.at(3, 4, 0))};
  const int64_t cone[3] = {find_face(b.mesh, b.at(5, 2, n), b.at(6, 2, n), b.at(6, 3, n)),
                           find_face(b.mesh, b.at(5, 6, n), b.at(6, 6, n), b.at(6, 7, n)),
                           find_face(b.mesh, b.at(2, 5, n), b.at(3, 5, n), b.at(3, 6, n))};
  for (int k = 0; k < 3; ++k) CHECK(improper(b.mesh, rim[k], cone[k]));
  const MeshDiagnosis in_d = gravifix::diagnose_mesh(b.mesh);
  REQUIRE(in_d.boundary_loops == 1);
  REQUIRE(in_d.nonmanifold_vertices == 0);

  const CleanResult r = gravifix::clean_mesh(b.mesh);
  INFO("remaining: " << joined(r.log.remaining));
  CHECK(r.log.success);
  check_independently_clean(r.mesh);
  check_provenance(b.mesh, r);
  CHECK(r.log.native_boundary_edges == 3);
  CHECK(boundary_edges_by_coords(r.mesh) == native);
  CHECK(gravifix::diagnose_mesh(r.mesh).boundary_loops == 1);
  CHECK(r.log.removed_components.empty());
}

TEST_CASE("clean: a tiny native hole inside a repaired region stays open", "[clean]") {
  // The same missing bottom triangle H, but now the top vertices (2..5, 2..5) are pushed flat onto
  // the bottom (shifted by (0.25, 0.5) so no corner lands on a bottom vertex or edge): the pushed
  // faces overlap, coplanar, every bottom face around H's corners, so the region the repair removes
  // surrounds H completely. Its outline is then two loops, the outer one and H's rim; H must stay
  // a hole, not be covered by the patch of the outer loop.
  // KNOWN FAILING (src/mesh/clean_loop.cpp, fill_created_holes): the fill graph's two cycles are
  // patched as two separate disks. The outer patch covers H; the inner one (H's rim) becomes a lone
  // triangle that keep_largest_component then drops, and with it the native edges (so verify()
  // no longer counts them missing: log.success stays true and the status says native=3/3).
  const int n = 8;
  Box b = make_box(n);
  const int64_t hole = find_face(b.mesh, b.at(3, 3, 0), b.at(4, 4, 0), b.at(3, 4, 0));
  REQUIRE(hole >= 0);
  b.mesh.triangles.erase(b.mesh.triangles.begin() + 3 * hole, b.mesh.triangles.begin() + 3 * hole + 3);
  const std::set<CoordEdge> native = boundary_edges_by_coords(b.mesh);
  REQUIRE(native.size() == 3);
  for (int i = 2; i <= 5; ++i)
    for (int j = 2; j <= 5; ++j) set_position(b.mesh, b.at(i, j, n), i + 0.25, j + 0.5, 0);
  REQUIRE(gravifix::find_self_intersections(b.mesh).pairs.size() > 0);
  REQUIRE(gravifix::diagnose_mesh(b.mesh).boundary_loops == 1);

  const CleanResult r = gravifix::clean_mesh(b.mesh);
  std::string removed;
  for (const auto& c : r.log.removed_components) removed += std::to_string(c.faces) + " faces; ";
  INFO("remaining: " << joined(r.log.remaining) << "; removed components: " << removed);
  CHECK(r.log.success);
  check_independently_clean(r.mesh);
  check_provenance(b.mesh, r);
  CHECK(r.log.native_boundary_edges == 3);
  const std::set<CoordEdge> out = boundary_edges_by_coords(r.mesh);
  std::size_t lost = 0;
  for (const CoordEdge& e : native) lost += out.count(e) == 0;
  CHECK(lost == 0);
  CHECK(out.size() == 3);
  CHECK(gravifix::diagnose_mesh(r.mesh).boundary_loops == 1);
  // The status string must not claim native edges that the output no longer has.
  CHECK(gravifix::diagnose_mesh(r.mesh).boundary_edges == r.log.native_boundary_edges - r.log.native_edges_missing);
}

TEST_CASE("clean: a boundary vertex flung far away in the plane is repaired with a patch of bounded size", "[clean]") {
  // A scanner outlier on the rim: the faces at one corner of a flat 20x20 grid become huge and
  // overlap the grid. Removing them opens a hole whose outline runs out to the far corner (native
  // edges, restored by the patch). Refining that patch to the grid's scale once made 11K vertices
  // for a corner 1e3 away, which met the grid again, larger each iteration (156K intersecting
  // pairs and 1 GB by the third; 10 GB at 1e10). The patch is now refined at most to the square of
  // its outline's length.
  const double far = GENERATE(1e3, 1e6, 1e10);
  INFO("corner moved to " << far);
  IndexedMesh m = unit_grid(20);
  m.positions[0] = far, m.positions[1] = -far;
  // Written with double coordinates here; see the float case below.
  m.double_precision = true;
  const double t0 = gftest::cpu_seconds();
  const CleanResult r = gravifix::clean_mesh(m);
  const double seconds = gftest::cpu_seconds() - t0;
  INFO("remaining: " << joined(r.log.remaining) << "; " << seconds << " CPU s, " << r.mesh.face_count() << " faces");
  CHECK(seconds < 10 * gftest::kBuildSlowdown);
  CHECK(r.mesh.face_count() < 4 * m.face_count());
  if (far < 1e9) {
    CHECK(r.log.success);
    check_independently_clean(r.mesh);
    CHECK(r.log.native_edges_missing == 0);
  } else {
    // At 1e10 the patch over the removed corner still meets the grid (its triangles are needles
    // from the far corner): the loop sees it is not converging, undoes that fill and stops. The
    // corner's faces are gone, no intersection is left, and the open hole is reported.
    CHECK_FALSE(r.log.success);
    REQUIRE_FALSE(r.log.iterations.empty());
    CHECK(r.log.iterations.back().faces_undone > 0);
    CHECK(r.log.output_intersecting_pairs == 0);
    CHECK(gravifix::find_self_intersections(r.mesh).pairs.empty());
    CHECK(r.log.open_created_edges > 0);
    CHECK(std::find_if(r.log.remaining.begin(), r.log.remaining.end(), [](const std::string& x) {
            return x.rfind("open_created_edges=", 0) == 0;
          }) != r.log.remaining.end());
  }
}

TEST_CASE("clean: pieces split by a crack are joined where their boundary edges meet, not where single vertices do", "[clean]") {
  // Two flat grids 0.1 apart (the join tolerance is 0.25 median edges): with the same spacing
  // their facing boundary edges pair up and the pieces become one; with the right one twice as
  // fine only every other vertex has a partner, and snapping those once made pinches, removed the
  // larger piece and stretched the smaller one's outline into a zig-zag (reported clean).
  SECTION("matching spacing: joined into one piece") {
    IndexedMesh m;
    gftest::append_flat_grid(m, 0.0, 1.0, 10, 20);
    gftest::append_flat_grid(m, 10.1, 1.0, 10, 20);
    const CleanResult r = gravifix::clean_mesh(m);
    INFO("remaining: " << joined(r.log.remaining));
    CHECK(r.log.success);
    CHECK(r.log.components_joined == 1);
    CHECK(r.log.vertices_snapped == 21);
    CHECK(r.log.removed_components.empty());
    const MeshDiagnosis d = gravifix::diagnose_mesh(r.mesh);
    CHECK(d.shells == 1);
    CHECK(d.boundary_loops == 1);
    CHECK(r.mesh.face_count() == m.face_count());
    check_independently_clean(r.mesh);
  }
  SECTION("spacing 1 against 0.5: not joined, the larger piece kept as it was") {
    IndexedMesh m;
    gftest::append_flat_grid(m, 0.0, 1.0, 10, 20);   // area 200
    gftest::append_flat_grid(m, 10.1, 0.498, 20, 40);  // area 199.2
    const CleanResult r = gravifix::clean_mesh(m);
    INFO("remaining: " << joined(r.log.remaining));
    CHECK(r.log.success);
    CHECK(r.log.components_joined == 0);
    CHECK(r.log.vertices_snapped == 0);
    REQUIRE(r.log.removed_components.size() == 1);
    CHECK(r.log.removed_components[0].faces == 1600);
    // The kept piece is the first grid, bit for bit.
    CHECK(r.mesh.face_count() == 400);
    CHECK(r.mesh.vertex_count() == 231);
    std::size_t moved = 0;
    for (std::size_t i = 0; i < 3 * 231; ++i) moved += !same_bits(r.mesh.positions[i], m.positions[i]);
    CHECK(moved == 0);
    CHECK(gravifix::diagnose_mesh(r.mesh).boundary_edges == 60);
  }
}

TEST_CASE("clean: with float output, new vertices are rounded to float before the checks", "[clean]") {
  // The output is written with the input's precision. A patch vertex made in double and rounded
  // only on writing once gave a file with 13 intersecting pairs that the verification, run in
  // double, called clean (the rim outlier above, 1e3 away, float). Now every check sees floats.
  IndexedMesh m = unit_grid(20);
  m.positions[0] = 1e3, m.positions[1] = -1e3;
  m.double_precision = false;
  const CleanResult r = gravifix::clean_mesh(m);
  INFO("remaining: " << joined(r.log.remaining));
  std::size_t not_float = 0;
  for (double x : r.mesh.positions) not_float += double(static_cast<float>(x)) != x;
  CHECK(not_float == 0);
  CHECK(r.log.output_intersecting_pairs == gravifix::find_self_intersections(r.mesh).pairs.size());
  if (r.log.success) check_independently_clean(r.mesh);
  else CHECK_FALSE(r.log.remaining.empty());
}

TEST_CASE("clean: faces that only touch at shared vertices and edges come out unchanged", "[clean]") {
  SECTION("a closed box with sharp creases") { check_unchanged(make_box(4, 0.75).mesh); }
  SECTION("a flat open sheet (coplanar neighbours, native border)") {
    IndexedMesh m;
    const int n = 6;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.positions.insert(m.positions.end(), {0.5 * i, 0.5 * j, 1.0});
    auto v = [&](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m.triangles.insert(m.triangles.end(), {v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    m.colors.assign(4 * m.vertex_count(), 0);
    for (std::size_t k = 0; k < m.colors.size(); ++k) m.colors[k] = static_cast<uint8_t>(k * 7);
    check_unchanged(m);
    CHECK(gravifix::diagnose_mesh(m).boundary_loops == 1);
  }
  SECTION("a closed pita 2^-30 thick: top and bottom meet only along the shared rim") {
    // Two 6x6 grids sharing their rim vertices (z = 0): the bottom is flat at z = 0 facing down,
    // the top's interior vertices sit 2^-30 above. Each rim edge has one top and one bottom face,
    // at a dihedral angle of almost zero; an epsilon test would call every rim pair intersecting.
    // Diagonals alternate so that no top face has three rim corners.
    const int n = 6;
    const double h = std::ldexp(1.0, -30);
    IndexedMesh m;
    std::map<std::array<int, 3>, uint32_t> id;  // (i, j, layer): rim vertices have layer 0 only
    auto vertex = [&](int i, int j, int layer) {
      const bool rim = i == 0 || j == 0 || i == n || j == n;
      const std::array<int, 3> key = {i, j, rim ? 0 : layer};
      auto it = id.find(key);
      if (it != id.end()) return it->second;
      const uint32_t x = static_cast<uint32_t>(m.vertex_count());
      m.positions.insert(m.positions.end(), {0.25 * i, 0.25 * j, key[2] ? h : 0.0});
      id.emplace(key, x);
      return x;
    };
    for (int layer : {0, 1})
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const uint32_t c00 = vertex(i, j, layer), c10 = vertex(i + 1, j, layer), c11 = vertex(i + 1, j + 1, layer),
                         c01 = vertex(i, j + 1, layer);
          std::array<uint32_t, 6> t = (i + j) % 2 == 0 ? std::array<uint32_t, 6>{c00, c10, c11, c00, c11, c01}
                                                       : std::array<uint32_t, 6>{c00, c10, c01, c10, c11, c01};
          if (layer == 0)
            for (int k = 0; k < 6; k += 3) std::swap(t[k + 1], t[k + 2]);  // the bottom faces down
          m.triangles.insert(m.triangles.end(), t.begin(), t.end());
        }
    const MeshDiagnosis d = gravifix::diagnose_mesh(m);
    REQUIRE(d.boundary_edges == 0);
    REQUIRE(d.nonmanifold_edges == 0);
    REQUIRE(d.inconsistent_edges == 0);
    REQUIRE(d.degenerate_faces == 0);
    REQUIRE(d.euler_characteristic == 2);
    check_unchanged(m);
  }
}

// ---- 3. Real scans --------------------------------------------------------------------------------

TEST_CASE("clean: the Stanford bunny keeps its 5 native holes", "[clean][real]") {
  if (!shared_data_present()) return;
  const std::string path = std::string(GRAVIFIX_SHARED_DATA) + "/stanford_bunny/reconstruction/bun_zipper.ply";
  const IndexedMesh in = gravifix::read_ply(path).mesh;
  const std::set<CoordEdge> native = boundary_edges_by_coords(in);
  REQUIRE(native.size() == 223);
  const double t0 = gftest::cpu_seconds();
  const CleanResult r = gravifix::clean_mesh(in);
  const double seconds = gftest::cpu_seconds() - t0;
  INFO("remaining: " << joined(r.log.remaining) << "; " << seconds << " CPU s");
  CHECK(r.log.success);
  check_independently_clean(r.mesh);
  check_provenance(in, r);
  const MeshDiagnosis d = gravifix::diagnose_mesh(r.mesh);
  CHECK(d.boundary_loops == 5);
  CHECK(d.boundary_edges == 223);
  const bool same_boundary = boundary_edges_by_coords(r.mesh) == native;
  CHECK(same_boundary);
  CHECK(r.log.native_boundary_edges == 223);
  CHECK(r.log.native_boundary_loops == 5);
  CHECK(r.log.unreferenced_vertices_dropped == 1113);
  // docs/status-string.md gives the bunny's status string as its first example.
  CHECK(gravifix::clean_status(r.log).str() ==
        "GFX1;v=35947>34834;f=69451>69451;shells=1>1;loops=5>5;nme=0>0;nmv=0>0;deg=0>0;dupv=0>0;dupf=0>0;si=0>0;"
        "flip=0>0;native=223/223;filled=0;dropped=0;iter=1;result=clean");
  CHECK(seconds < 10 * gftest::kBuildSlowdown);
}

TEST_CASE("clean: the zipper bunnies res2 and res4 (flaps and rim faces stored twice) come out clean", "[clean][real]") {
  // Both ended partial: a flap stored twice with both windings won a non-manifold edge over the
  // face it lay on (see "a flap stored twice over a face..."), and rim faces dropped at
  // non-manifold edges left notches in native holes that no fill may close. The notches now
  // widen the native hole (docs/clean.md, stage 2).
  if (!shared_data_present()) return;
  for (const char* rel : {"stanford_bunny/reconstruction/bun_zipper_res2.ply", "stanford_bunny/reconstruction/bun_zipper_res4.ply"}) {
    INFO(rel);
    const IndexedMesh in = gravifix::read_ply(std::string(GRAVIFIX_SHARED_DATA) + "/" + rel).mesh;
    const CleanResult r = gravifix::clean_mesh(in);
    INFO(gravifix::clean_status(r.log).str() << "; remaining: " << joined(r.log.remaining));
    CHECK(r.log.success);
    CHECK(r.log.native_edges_missing == 0);
    CHECK(r.log.rim_edges_made_native > 0);
    check_independently_clean(r.mesh);
    const MeshDiagnosis d = gravifix::diagnose_mesh(in), out = gravifix::diagnose_mesh(r.mesh);
    CHECK(out.boundary_loops == d.boundary_loops);  // the native holes, none closed, none added
    CHECK(out.boundary_edges == r.log.native_boundary_edges);
  }
}

TEST_CASE("clean: real scans come out as one clean shell, or say what remains", "[clean][real]") {
  if (!shared_data_present()) return;
  const char* files[] = {"meshlab_sample/many_small_holes.ply",
                         "meshlab_sample/non_manif_hole.ply",
                         "meshlab_sample/rangemaps/lato000.ply",
                         "meshlab_sample/rangemaps/lato180.ply",
                         "stanford_bunny/variants/bun000_triangulated_vcg.ply",
                         "3dhop/laurana.ply",
                         "meshlab_sample/Laurana50k.ply",
                         "stanford_bunny/reconstruction/bun_zipper_res2.ply",
                         "stanford_bunny/reconstruction/bun_zipper_res3.ply",
                         "stanford_bunny/reconstruction/bun_zipper_res4.ply",
                         "stanford_bunny/reconstruction/bun_zipper.ply",
                         "meshlab_sample/laurana500.ply",
                         "meshlab_sample/screwdriver.ply",
                         "3dhop/gargo.ply",
                         "3dhop/mesh_vc.ply"};
  for (const char* rel : files) {
    DYNAMIC_SECTION(rel) {
      const IndexedMesh in = gravifix::read_ply(std::string(GRAVIFIX_SHARED_DATA) + "/" + rel).mesh;
      const double t0 = gftest::cpu_seconds();
      const CleanResult r = gravifix::clean_mesh(in);
      const double seconds = gftest::cpu_seconds() - t0;
      INFO(rel << ": remaining: " << joined(r.log.remaining) << "; " << seconds << " CPU s");
      CHECK(seconds < 10 * gftest::kBuildSlowdown);
      check_provenance(in, r);
      // The README's claim: every real mesh here comes out clean.
      CHECK(r.log.success);
      if (r.log.success) {
        check_independently_clean(r.mesh);
      } else {
        // Partial: the log must say what, and what it says must be true of the output.
        WARN(rel << " is partial after clean: " << joined(r.log.remaining));
        REQUIRE_FALSE(r.log.remaining.empty());
        const MeshDiagnosis d = gravifix::diagnose_mesh(r.mesh);
        const uint64_t si = gravifix::find_self_intersections(r.mesh).pairs.size();
        // Open created edges: more boundary edges than the native ones still open.
        const bool open_created = d.boundary_edges > r.log.native_boundary_edges - r.log.native_edges_missing;
        const bool really_not_clean = d.nonmanifold_edges || d.nonmanifold_vertices || d.degenerate_faces ||
                                      d.duplicate_vertices || d.duplicate_faces || d.inconsistent_edges || si ||
                                      d.shells != 1 || r.log.native_edges_missing || open_created;
        CHECK(really_not_clean);
        CHECK(r.log.output_intersecting_pairs == si);
        CHECK(r.log.output.shells == d.shells);
      }
      // What stays open is native: on success, every boundary edge of the output is one of the
      // native edges the status string says were kept.
      const MeshDiagnosis out_d = gravifix::diagnose_mesh(r.mesh);
      if (r.log.success) CHECK(out_d.boundary_edges == r.log.native_boundary_edges - r.log.native_edges_missing);
      // On a scan that is one shell with no non-manifold edge or vertex and no pinch, every input
      // boundary edge is native and nothing may take it away (no component to drop, no pinch to widen).
      // (Laurana50k.ply's 3-edge native hole among intersecting faces is the hard case here: the
      // loop's ring removal surrounds it, and it must come out open; see "a tiny native hole
      // inside a repaired region stays open".)
      const MeshDiagnosis in_d = gravifix::diagnose_mesh(in);
      if (in_d.shells == 1 && in_d.nonmanifold_edges == 0 && in_d.nonmanifold_vertices == 0 &&
          r.log.pinch_vertices == 0) {
        const std::set<CoordEdge> in_boundary = boundary_edges_by_coords(in);
        const std::set<CoordEdge> out_boundary = boundary_edges_by_coords(r.mesh);
        std::size_t lost = 0;
        for (const CoordEdge& e : in_boundary) lost += out_boundary.count(e) == 0;
        CHECK(lost == 0);
        const bool same_boundary = out_boundary == in_boundary;
        CHECK(same_boundary);
        CHECK(out_d.boundary_loops == in_d.boundary_loops);
      }
      // A scan with native holes keeps some open whatever the outcome (the closed ones have none).
      if (in_d.boundary_loops > 0) CHECK(out_d.boundary_loops >= 1);
    }
  }
}
