#include "diagnose.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "../stream/mapped_file.hpp"
#include "edge_map.hpp"
#include "exact_predicates.hpp"
#include "spatial_order.hpp"
#include "union_find.hpp"
#include "vertex_fans.hpp"

namespace gravifix {

namespace {

class StepClock {
 public:
  explicit StepClock(std::vector<StepTiming>* out) : out_(out), t0_(std::chrono::steady_clock::now()) {}
  void lap(const char* step) {
    auto t = std::chrono::steady_clock::now();
    if (out_) out_->push_back({step, std::chrono::duration<double>(t - t0_).count()});
    t0_ = t;
  }

 private:
  std::vector<StepTiming>* out_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace

namespace {

MeshDiagnosis diagnose_in_order(const IndexedMesh& mesh, std::vector<StepTiming>* timings, const DiagnoseScope* scope) {
  MeshDiagnosis d;
  const std::vector<uint8_t>* cv = scope ? scope->counted_vertex : nullptr;
  const std::vector<uint8_t>* cf = scope ? scope->counted_face : nullptr;
  auto vertex_counted = [cv](std::size_t v) { return !cv || (*cv)[v]; };
  auto face_counted = [cf](std::size_t f) { return !cf || (*cf)[f]; };
  const std::size_t nv = mesh.vertex_count();
  const std::size_t nf = mesh.face_count();
  const double* P = mesh.positions.data();
  const uint32_t* T = mesh.triangles.data();
  d.vertices = nv;
  d.faces = nf;
  StepClock clock(timings);

  // --- vertices: invalid, bounding box, duplicates ---------------------------------------
  std::vector<uint8_t> finite(nv);
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t v = 0; v < nv; ++v) {
    const double* p = P + 3 * v;
    finite[v] = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    if (!finite[v]) {
      ++d.invalid_vertices;
      continue;
    }
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
  }
  if (d.invalid_vertices < nv)
    d.bbox_diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                (hi[2] - lo[2]) * (hi[2] - lo[2]));
  std::vector<std::pair<uint32_t, uint32_t>> same_position;  // consecutive vertices of one position
  {
    std::vector<uint32_t> order;
    order.reserve(nv - d.invalid_vertices);
    advise_huge_pages(order.data(), order.capacity() * sizeof(uint32_t));
    for (std::size_t v = 0; v < nv; ++v)
      if (finite[v]) order.push_back(static_cast<uint32_t>(v));
    // Value comparison, so -0.0 and +0.0 are the same coordinate.
    auto less = [P](uint32_t a, uint32_t b) {
      const double *p = P + 3 * std::size_t(a), *q = P + 3 * std::size_t(b);
      if (p[0] != q[0]) return p[0] < q[0];
      if (p[1] != q[1]) return p[1] < q[1];
      return p[2] < q[2];
    };
    // Ties by id, so "an earlier vertex" is the same one in every cluster that sees the group.
    tbb::parallel_sort(order.begin(), order.end(),
                       [&](uint32_t a, uint32_t b) { return less(a, b) || (!less(b, a) && a < b); });
    for (std::size_t i = 1; i < order.size(); ++i)
      if (!less(order[i - 1], order[i])) {
        if (vertex_counted(order[i])) ++d.duplicate_vertices;
        if (!scope) same_position.push_back({order[i - 1], order[i]});
      }
  }
  clock.lap("duplicate vertices");

  // --- faces: degenerate, area ---------------------------------------------------------------
  struct FaceSums {
    uint64_t degenerate = 0, repeated = 0;
    double area = 0;
  };
  FaceSums fs = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, nf, 1 << 14), FaceSums{},
      [&](const tbb::blocked_range<std::size_t>& r, FaceSums s) {
        for (std::size_t f = r.begin(); f < r.end(); ++f) {
          const uint32_t* t = T + 3 * f;
          if (!face_counted(f)) continue;
          if (has_repeated_index(t)) {
            ++s.repeated;
            ++s.degenerate;
            continue;
          }
          const double *a = P + 3 * std::size_t(t[0]), *b = P + 3 * std::size_t(t[1]), *c = P + 3 * std::size_t(t[2]);
          if (!finite[t[0]] || !finite[t[1]] || !finite[t[2]]) continue;  // counted as invalid vertices
          if (exact::collinear3d(a, b, c)) {
            ++s.degenerate;
            continue;
          }
          const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
          const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
          const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
          s.area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        }
        return s;
      },
      [](FaceSums x, const FaceSums& y) {
        x.degenerate += y.degenerate;
        x.repeated += y.repeated;
        x.area += y.area;
        return x;
      });
  d.degenerate_faces = fs.degenerate;
  d.repeated_index_faces = fs.repeated;
  d.area = fs.area;
  clock.lap("degenerate faces");

  // --- duplicate faces: same vertex set, any winding -------------------------------------------
  // Without a scope they are found on the edge map below (a sort of every face's key cost as
  // much as building the map); faces with a repeated index, which have no edges, here.
  if (cf) {
    std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> keys(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      std::array<uint32_t, 3> k = {T[3 * f], T[3 * f + 1], T[3 * f + 2]};
      std::sort(k.begin(), k.end());
      keys[f] = {k, static_cast<uint32_t>(f)};
    }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < keys.size(); ++i)
      if (keys[i].first == keys[i - 1].first && face_counted(keys[i].second)) ++d.duplicate_faces;
  } else if (fs.repeated) {
    std::vector<std::array<uint32_t, 3>> keys;
    for (std::size_t f = 0; f < nf; ++f)
      if (has_repeated_index(T + 3 * f)) {
        std::array<uint32_t, 3> k = {T[3 * f], T[3 * f + 1], T[3 * f + 2]};
        std::sort(k.begin(), k.end());
        keys.push_back(k);
      }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < keys.size(); ++i)
      if (keys[i] == keys[i - 1]) ++d.duplicate_faces;
  }
  clock.lap("duplicate faces");

  // --- shells and unreferenced vertices ---------------------------------------------------------
  std::vector<uint8_t> referenced(nv, 0);
  if (!scope) {
    UnionFind uf(nv);
    for (std::size_t f = 0; f < nf; ++f) {
      const uint32_t* t = T + 3 * f;
      referenced[t[0]] = referenced[t[1]] = referenced[t[2]] = 1;
      uf.unite(t[0], t[1]);
      uf.unite(t[0], t[2]);
    }
    for (std::size_t v = 0; v < nv; ++v) {
      if (!referenced[v]) ++d.unreferenced_vertices;
      else if (uf.find(static_cast<uint32_t>(v)) == v) ++d.shells;
    }
    // Welded: a root counts when some referenced vertex of its set exists (a set may now also
    // hold unreferenced copies).
    for (auto [a, b] : same_position) uf.unite(a, b);
    std::vector<uint8_t> seen_root(nv, 0);
    for (std::size_t v = 0; v < nv; ++v)
      if (referenced[v]) {
        const uint32_t r = uf.find(static_cast<uint32_t>(v));
        if (!seen_root[r]) seen_root[r] = 1, ++d.welded_shells;
      }
  }
  std::vector<std::pair<uint32_t, uint32_t>>().swap(same_position);
  clock.lap("shells");

  // --- edges: boundary, non-manifold, orientation; fans for non-manifold vertices ---------------
  // Faces with a repeated index have no proper edges; they are left out of edge analysis.
  EdgeMap edge_map;
  edge_map.build(mesh.triangles);
  const auto& edges = edge_map.entries();
  clock.lap("edge sort");

  // Edges in parallel over runs of entries cut at edge boundaries; what the serial part needs
  // (boundary edges for the loops, in key order) is gathered per run.
  struct EdgeSums {
    uint64_t edges = 0, boundary = 0, nonmanifold = 0, inconsistent = 0, duplicate_faces = 0;
    std::vector<std::pair<uint32_t, uint32_t>> boundary_pairs;
  };
  constexpr std::size_t kRun = 1 << 16;
  std::vector<std::size_t> run_start;
  for (std::size_t i = 0; i < edges.size(); i += kRun) {
    std::size_t b = i;
    while (b > 0 && b < edges.size() && edges[b].key == edges[b - 1].key) ++b;
    if (run_start.empty() || b > run_start.back()) run_start.push_back(b);
  }
  run_start.push_back(edges.size());
  std::vector<EdgeSums> runs(run_start.size() - 1);
  tbb::parallel_for(std::size_t(0), runs.size(), [&](std::size_t r) {
    EdgeSums& s = runs[r];
    std::vector<std::pair<uint32_t, uint32_t>> by_third;  // (third vertex, face) of one edge's faces
    for (std::size_t i = run_start[r]; i < run_start[r + 1];) {
      std::size_t j = i + 1;
      while (j < edges.size() && edges[j].key == edges[i].key) ++j;
      const std::size_t n = j - i;
      ++s.edges;
      const uint32_t h0 = edges[i].he;
      if (vertex_counted(std::min(T[h0], T[next_corner(h0)]))) {
        if (n == 1) {
          ++s.boundary;
          s.boundary_pairs.push_back({T[h0], T[next_corner(h0)]});
        } else {
          if (n > 2) ++s.nonmanifold;
          if (n == 2 && T[h0] == T[edges[i + 1].he]) ++s.inconsistent;
        }
      }
      // A face is a duplicate when an earlier face has its third vertex across one of its edges;
      // it is counted at its first edge (corner 0 to 1) only.
      if (n == 2 && !cf) {
        const uint32_t h1 = edges[i + 1].he;  // entries are in half-edge order: h1's face is the later
        s.duplicate_faces += T[prev_corner(h0)] == T[prev_corner(h1)] && h1 % 3 == 0;
      } else if (n > 2 && !cf) {
        by_third.clear();
        for (std::size_t k = i; k < j; ++k) by_third.push_back({T[prev_corner(edges[k].he)], edges[k].he / 3});
        std::sort(by_third.begin(), by_third.end());
        for (std::size_t k = i; k < j; ++k) {
          const uint32_t h = edges[k].he;
          if (h % 3 != 0) continue;
          auto first = std::lower_bound(by_third.begin(), by_third.end(), std::pair<uint32_t, uint32_t>{T[prev_corner(h)], 0});
          s.duplicate_faces += first->second != h / 3;
        }
      }
      i = j;
    }
  });
  UnionFind boundary(nv);
  std::vector<uint8_t> on_boundary(nv, 0);
  uint64_t edge_count = 0;
  for (const EdgeSums& s : runs) {
    edge_count += s.edges;
    d.boundary_edges += s.boundary;
    d.nonmanifold_edges += s.nonmanifold;
    d.inconsistent_edges += s.inconsistent;
    if (!cf) d.duplicate_faces += s.duplicate_faces;
    for (auto [a, b] : s.boundary_pairs) {
      if (scope && scope->boundary_edges) scope->boundary_edges->push_back({a, b});
      on_boundary[a] = on_boundary[b] = 1;
      boundary.unite(a, b);
    }
  }
  std::vector<EdgeSums>().swap(runs);
  edge_map.clear();
  for (std::size_t v = 0; v < nv && !scope; ++v)
    if (on_boundary[v] && boundary.find(static_cast<uint32_t>(v)) == v) ++d.boundary_loops;
  clock.lap("edges and boundary loops");

  {
    const std::vector<FanCorner> fans = vertex_fans(
        T, nf, nv, [&](std::size_t f) { return !has_repeated_index(T + 3 * f); }, [](uint32_t) { return true; });
    for (std::size_t i = 0; i < fans.size(); ++i)
      if ((i == 0 || fans[i].v != fans[i - 1].v) && vertex_counted(fans[i].v)) ++d.nonmanifold_vertices;
  }
  clock.lap("non-manifold vertices");

  if (scope) return d;
  d.euler_characteristic = static_cast<int64_t>(nv - d.unreferenced_vertices) - static_cast<int64_t>(edge_count) +
                           static_cast<int64_t>(nf - d.repeated_index_faces);
  return d;
}

}  // namespace

// Every count is a property of the surface, not of its numbering, but the passes sort and walk by
// vertex id: a shuffled 4.4M-face scan took 2.6x the time. Such a mesh is diagnosed in canonical
// order. A scope names elements by the caller's ids (and decides an edge by its lower id), so a
// scoped diagnosis keeps the caller's numbering.
MeshDiagnosis diagnose_mesh(const IndexedMesh& mesh, std::vector<StepTiming>* timings, const DiagnoseScope* scope) {
  if (scope || numbering_is_local(mesh)) return diagnose_in_order(mesh, timings, scope);
  const auto t0 = std::chrono::steady_clock::now();
  IndexedMesh canonical;
  canonical_order(mesh, canonical);
  if (timings)
    timings->push_back({"renumber", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
  return diagnose_in_order(canonical, timings, nullptr);
}

}  // namespace gravifix
