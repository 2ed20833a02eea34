// diagnose_mesh: every count of MeshDiagnosis, one pass per step (vertices, face shapes,
// duplicate faces, shells, edges and boundary loops, non-manifold vertices), each timed.
#include "diagnose.hpp"
#include "core/memory.hpp"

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
#include "vec3.hpp"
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

// One edge's counts, gathered per run of the edge map so runs can be counted in parallel; what
// the serial part needs (boundary edges for the loops, in key order) is kept per run.
struct EdgeSums {
  uint64_t edges = 0, boundary = 0, nonmanifold = 0, inconsistent = 0, duplicate_faces = 0;
  std::vector<std::pair<uint32_t, uint32_t>> boundary_pairs;
};

// The passes of one diagnosis, in the order diagnose_in_order runs them; each fills its counts of
// `d` and times itself. A scope restricts what is counted (see DiagnoseScope).
class Diagnoser {
 public:
  Diagnoser(const IndexedMesh& mesh, std::vector<StepTiming>* timings, const DiagnoseScope* scope)
      : mesh_(mesh),
        scope_(scope),
        cv_(scope ? scope->counted_vertex : nullptr),
        cf_(scope ? scope->counted_face : nullptr),
        nv_(mesh.vertex_count()),
        nf_(mesh.face_count()),
        P_(mesh.positions.data()),
        T_(mesh.triangles.data()),
        clock_(timings) {
    d_.vertices = nv_;
    d_.faces = nf_;
  }

  void count_vertices();
  void count_face_shapes();
  void count_duplicate_faces_by_key();
  void count_shells();
  void count_edges();
  void count_nonmanifold_vertices();
  MeshDiagnosis finish();

 private:
  bool vertex_counted(std::size_t v) const { return !cv_ || (*cv_)[v]; }
  bool face_counted(std::size_t f) const { return !cf_ || (*cf_)[f]; }
  void find_duplicate_vertices();
  std::vector<std::size_t> edge_runs(const EdgeMap::Entries& edges) const;
  void count_edge_run(const EdgeMap::Entries& edges, std::size_t begin, std::size_t end, EdgeSums& s) const;
  void join_edge_runs(const std::vector<EdgeSums>& runs);

  const IndexedMesh& mesh_;
  const DiagnoseScope* scope_;
  const std::vector<uint8_t>* cv_;
  const std::vector<uint8_t>* cf_;
  const std::size_t nv_, nf_;
  const double* P_;
  const uint32_t* T_;
  StepClock clock_;
  MeshDiagnosis d_;
  std::vector<uint8_t> finite_;
  std::vector<std::pair<uint32_t, uint32_t>> same_position_;  // consecutive vertices of one position
  uint64_t edge_count_ = 0;
};

// Invalid vertices, the bounding box, duplicate vertices.
void Diagnoser::count_vertices() {
  finite_.assign(nv_, 0);
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t v = 0; v < nv_; ++v) {
    const double* p = P_ + 3 * v;
    finite_[v] = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    if (!finite_[v]) {
      ++d_.invalid_vertices;
      continue;
    }
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
  }
  if (d_.invalid_vertices < nv_)
    d_.bbox_diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                 (hi[2] - lo[2]) * (hi[2] - lo[2]));
  if (!scope_ || scope_->duplicate_vertices) find_duplicate_vertices();
  clock_.lap("duplicate vertices");
}

// Finite vertices sorted by position; each one equal to the one before it is a duplicate.
void Diagnoser::find_duplicate_vertices() {
  std::vector<uint32_t> order;
  order.reserve(nv_ - d_.invalid_vertices);
  advise_huge_pages(order.data(), order.capacity() * sizeof(uint32_t));
  for (std::size_t v = 0; v < nv_; ++v)
    if (finite_[v]) order.push_back(static_cast<uint32_t>(v));
  // Value comparison, so -0.0 and +0.0 are the same coordinate.
  const double* P = P_;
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
      if (vertex_counted(order[i])) ++d_.duplicate_vertices;
      if (!scope_) same_position_.push_back({order[i - 1], order[i]});
    }
}

// Degenerate faces (repeated index, or exactly collinear corners) and the total area.
void Diagnoser::count_face_shapes() {
  struct FaceSums {
    uint64_t degenerate = 0, repeated = 0;
    double area = 0;
  };
  FaceSums fs = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, nf_, 1 << 14), FaceSums{},
      [&](const tbb::blocked_range<std::size_t>& r, FaceSums s) {
        for (std::size_t f = r.begin(); f < r.end(); ++f) {
          const uint32_t* t = T_ + 3 * f;
          if (!face_counted(f)) continue;
          if (has_repeated_index(t)) {
            ++s.repeated;
            ++s.degenerate;
            continue;
          }
          const double *a = P_ + 3 * std::size_t(t[0]), *b = P_ + 3 * std::size_t(t[1]), *c = P_ + 3 * std::size_t(t[2]);
          if (!finite_[t[0]] || !finite_[t[1]] || !finite_[t[2]]) continue;  // counted as invalid vertices
          if (exact::collinear3d(a, b, c)) {
            ++s.degenerate;
            continue;
          }
          const Vec3 pa = vec3_at(a, 0);
          s.area += 0.5 * norm(cross(vec3_at(b, 0) - pa, vec3_at(c, 0) - pa));
        }
        return s;
      },
      [](FaceSums x, const FaceSums& y) {
        x.degenerate += y.degenerate;
        x.repeated += y.repeated;
        x.area += y.area;
        return x;
      });
  d_.degenerate_faces = fs.degenerate;
  d_.repeated_index_faces = fs.repeated;
  d_.area = fs.area;
  clock_.lap("degenerate faces");
}

// Duplicate faces (same vertex set, any winding) among the faces with a repeated index (which
// have no edges), by sorting their sorted index triples (ties by face, so the later face is the
// duplicate); the others are found on the edge map (count_edges), which costs less than a sort
// of every key. Both count a duplicate only when it is a counted face.
void Diagnoser::count_duplicate_faces_by_key() {
  if (d_.repeated_index_faces) {
    std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> keys;
    for (std::size_t f = 0; f < nf_; ++f)
      if (has_repeated_index(T_ + 3 * f)) {
        std::array<uint32_t, 3> k = {T_[3 * f], T_[3 * f + 1], T_[3 * f + 2]};
        std::sort(k.begin(), k.end());
        keys.push_back({k, static_cast<uint32_t>(f)});
      }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < keys.size(); ++i)
      if (keys[i].first == keys[i - 1].first && face_counted(keys[i].second)) ++d_.duplicate_faces;
  }
  clock_.lap("duplicate faces");
}

// Shells, welded shells and unreferenced vertices (global counts: not with a scope).
void Diagnoser::count_shells() {
  if (!scope_) {
    std::vector<uint8_t> referenced(nv_, 0);
    UnionFind uf(nv_);
    for (std::size_t f = 0; f < nf_; ++f) {
      const uint32_t* t = T_ + 3 * f;
      referenced[t[0]] = referenced[t[1]] = referenced[t[2]] = 1;
      uf.unite(t[0], t[1]);
      uf.unite(t[0], t[2]);
    }
    for (std::size_t v = 0; v < nv_; ++v) {
      if (!referenced[v]) ++d_.unreferenced_vertices;
      else if (uf.find(static_cast<uint32_t>(v)) == v) ++d_.shells;
    }
    // Welded: a root counts when some referenced vertex of its set exists (a set may now also
    // hold unreferenced copies).
    for (auto [a, b] : same_position_) uf.unite(a, b);
    std::vector<uint8_t> seen_root(nv_, 0);
    for (std::size_t v = 0; v < nv_; ++v)
      if (referenced[v]) {
        const uint32_t r = uf.find(static_cast<uint32_t>(v));
        if (!seen_root[r]) seen_root[r] = 1, ++d_.welded_shells;
      }
  }
  std::vector<std::pair<uint32_t, uint32_t>>().swap(same_position_);
  clock_.lap("shells");
}

// Boundary, non-manifold and inconsistent edges, duplicate faces (unscoped), boundary loops.
// Faces with a repeated index have no proper edges; they are left out of edge analysis.
void Diagnoser::count_edges() {
  EdgeMap edge_map;
  edge_map.build(mesh_.triangles);
  const auto& edges = edge_map.entries();
  clock_.lap("edge sort");

  const std::vector<std::size_t> run_start = edge_runs(edges);
  std::vector<EdgeSums> runs(run_start.size() - 1);
  tbb::parallel_for(std::size_t(0), runs.size(),
                    [&](std::size_t r) { count_edge_run(edges, run_start[r], run_start[r + 1], runs[r]); });
  join_edge_runs(runs);
  std::vector<EdgeSums>().swap(runs);
  edge_map.clear();
  clock_.lap("edges and boundary loops");
}

// Starts of runs of about 64K entries, each moved forward to the start of an edge.
std::vector<std::size_t> Diagnoser::edge_runs(const EdgeMap::Entries& edges) const {
  constexpr std::size_t kRun = 1 << 16;
  std::vector<std::size_t> run_start;
  for (std::size_t i = 0; i < edges.size(); i += kRun) {
    std::size_t b = i;
    while (b > 0 && b < edges.size() && edges[b].key == edges[b - 1].key) ++b;
    if (run_start.empty() || b > run_start.back()) run_start.push_back(b);
  }
  run_start.push_back(edges.size());
  return run_start;
}

void Diagnoser::count_edge_run(const EdgeMap::Entries& edges, std::size_t begin, std::size_t end,
                               EdgeSums& s) const {
  const uint32_t* T = T_;
  std::vector<std::pair<uint32_t, uint32_t>> by_third;  // (third vertex, face) of one edge's faces
  for (std::size_t i = begin; i < end;) {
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
    if (n == 2) {
      const uint32_t h1 = edges[i + 1].he;  // entries are in half-edge order: h1's face is the later
      s.duplicate_faces += T[prev_corner(h0)] == T[prev_corner(h1)] && h1 % 3 == 0 && face_counted(h1 / 3);
    } else if (n > 2) {
      by_third.clear();
      for (std::size_t k = i; k < j; ++k) by_third.push_back({T[prev_corner(edges[k].he)], edges[k].he / 3});
      std::sort(by_third.begin(), by_third.end());
      for (std::size_t k = i; k < j; ++k) {
        const uint32_t h = edges[k].he;
        if (h % 3 != 0 || !face_counted(h / 3)) continue;
        auto first = std::lower_bound(by_third.begin(), by_third.end(), std::pair<uint32_t, uint32_t>{T[prev_corner(h)], 0});
        s.duplicate_faces += first->second != h / 3;
      }
    }
    i = j;
  }
}

// The runs' sums in key order; boundary loops by union-find over the boundary edges' vertices.
void Diagnoser::join_edge_runs(const std::vector<EdgeSums>& runs) {
  UnionFind boundary(nv_);
  std::vector<uint8_t> on_boundary(nv_, 0);
  for (const EdgeSums& s : runs) {
    edge_count_ += s.edges;
    d_.boundary_edges += s.boundary;
    d_.nonmanifold_edges += s.nonmanifold;
    d_.inconsistent_edges += s.inconsistent;
    d_.duplicate_faces += s.duplicate_faces;
    for (auto [a, b] : s.boundary_pairs) {
      if (scope_ && scope_->boundary_edges) scope_->boundary_edges->push_back({a, b});
      on_boundary[a] = on_boundary[b] = 1;
      boundary.unite(a, b);
    }
  }
  for (std::size_t v = 0; v < nv_ && !scope_; ++v)
    if (on_boundary[v] && boundary.find(static_cast<uint32_t>(v)) == v) ++d_.boundary_loops;
}

// Vertices whose corners form more than one fan (vertex_fans.hpp).
void Diagnoser::count_nonmanifold_vertices() {
  const uint32_t* T = T_;
  const std::vector<FanCorner> fans = vertex_fans(
      T, nf_, nv_, [&](std::size_t f) { return !has_repeated_index(T + 3 * f); }, [](uint32_t) { return true; });
  for (std::size_t i = 0; i < fans.size(); ++i)
    if ((i == 0 || fans[i].v != fans[i - 1].v) && vertex_counted(fans[i].v)) ++d_.nonmanifold_vertices;
  clock_.lap("non-manifold vertices");
}

// The Euler characteristic (global: not with a scope).
MeshDiagnosis Diagnoser::finish() {
  if (scope_) return d_;
  d_.euler_characteristic = static_cast<int64_t>(nv_ - d_.unreferenced_vertices) - static_cast<int64_t>(edge_count_) +
                            static_cast<int64_t>(nf_ - d_.repeated_index_faces);
  return d_;
}

MeshDiagnosis diagnose_in_order(const IndexedMesh& mesh, std::vector<StepTiming>* timings, const DiagnoseScope* scope) {
  Diagnoser d(mesh, timings, scope);
  d.count_vertices();
  d.count_face_shapes();
  d.count_duplicate_faces_by_key();
  d.count_shells();
  d.count_edges();
  d.count_nonmanifold_vertices();
  return d.finish();
}

}  // namespace

bool has_oriented_manifold_edges(const IndexedMesh& mesh) {
  const uint32_t* T = mesh.triangles.data();
  EdgeMap edge_map;
  edge_map.build(mesh.triangles);
  const EdgeMap::Entries& edges = edge_map.entries();
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    if (j - i > 2 || (j - i == 2 && T[edges[i].he] == T[edges[i + 1].he])) return false;
    i = j;
  }
  return true;
}

bool is_oriented_manifold(const IndexedMesh& mesh) {
  const uint32_t* T = mesh.triangles.data();
  if (!has_oriented_manifold_edges(mesh)) return false;
  return vertex_fans(
             T, mesh.face_count(), mesh.vertex_count(), [&](std::size_t f) { return !has_repeated_index(T + 3 * f); },
             [](uint32_t) { return true; })
      .empty();
}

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
