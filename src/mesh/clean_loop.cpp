// Stage 5 of the cleaning pipeline: the loop. Each iteration finds degenerate faces, topological
// defects and self-intersections, removes them with a small ring of neighbours, and fills every
// hole that cleaning created — never a native one. MeshFix (Attene 2010) fills every hole here.
//
// Which holes are "created" is decided without geometry: the native boundary half-edges were
// recorded before the loop (stage 4). The fill graph is
//   { reversed non-native boundary half-edges } ∪ { native half-edges whose face was removed },
// and its cycles are exactly the outlines of the removed regions: where a removed region touched
// a native hole, its outline runs along the removed native edges, so the patch restores them as
// boundary edges and the native hole keeps its outline.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "clean_work.hpp"
#include "exact_predicates.hpp"
#include "parallel_bucket.hpp"
#include "self_intersections.hpp"
#include "triangle_intersection.hpp"
#include "union_find.hpp"

namespace gravifix::clean_detail {

namespace {

// Faces around each vertex, alive faces only, as offsets + packed face ids.
// Each list in increasing face order.
struct VertexFaces {
  std::vector<uint32_t> offset, faces;
  /// Of the faces in `in` (default: the alive faces).
  void build(const Work& w, const std::vector<uint8_t>* in = nullptr) {
    const std::vector<uint8_t>& use = in ? *in : w.alive;
    offset = parallel_bucket<uint32_t>(w.nf(), w.nv(), faces, [&](std::size_t f, auto&& emit) {
      if (use[f])
        for (int k = 0; k < 3; ++k) emit(w.T[3 * f + k], static_cast<uint32_t>(f));
    });
  }
};

bool is_degenerate(const Work& w, std::size_t f) {
  const uint32_t* t = &w.T[3 * f];
  return has_repeated_index(t) || exact::collinear3d(w.pos(t[0]), w.pos(t[1]), w.pos(t[2]));
}

// Patch faces with the same vertex set as another alive face. Stage 1 removed the input's
// duplicates, so only a patch can make one, and it shares all three edges with its twin.
// `em` holds the faces at the scope's vertices; a patch face outside it was checked when new.
std::vector<uint32_t> duplicate_faces(const Work& w, const EdgeMap& em, const Scope& scope) {
  std::vector<uint32_t> out;
  for (std::size_t f = 0; f < w.nf(); ++f) {
    if (!w.alive[f] || !w.filled[f]) continue;
    const uint32_t* t = &w.T[3 * f];
    if (!scope.has(t[0])) continue;
    auto [lo, hi] = em.find(t[0], t[1]);
    for (std::size_t x = lo; x < hi; ++x) {
      const uint32_t g = em.entries()[x].he / 3;
      if (g == f || !w.alive[g]) continue;
      std::array<uint32_t, 3> a = {t[0], t[1], t[2]}, b = {w.T[3 * g], w.T[3 * g + 1], w.T[3 * g + 2]};
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a == b && (w.filled[g] == 0 || g < f)) out.push_back(static_cast<uint32_t>(f));
    }
  }
  return out;
}

// Faces of the smaller fans at non-manifold vertices (of the scope).
std::vector<uint32_t> nonmanifold_vertex_faces(const Work& w, const Scope& scope) {
  const std::vector<FanCorner> cs = nonmanifold_fans(w, scope.all ? nullptr : &scope);
  std::vector<uint32_t> out;
  // In a cluster every fan at a frozen vertex is a defect to defer (with its rings); in the band
  // the fan with a frozen face stays and the others go.
  for (const FanRange& fan : minor_fans(cs, w.defer_blocked ? nullptr : &w))
    for (std::size_t a = fan.begin; a < fan.end; ++a) out.push_back(cs[a].c / 3);
  return out;
}

// True when the faces `fs` around vertex v form one edge-connected fan with no edge at v used by
// more than two of them (a manifold umbrella, open or closed).
bool single_manifold_fan(const Work& w, uint32_t v, const std::vector<uint32_t>& fs) {
  // Each face at v contributes its two edges at v: (v, next) and (v, prev).
  std::unordered_map<uint32_t, std::vector<std::size_t>> by_other;
  for (std::size_t i = 0; i < fs.size(); ++i) {
    const uint32_t* t = &w.T[3 * std::size_t(fs[i])];
    if (has_repeated_index(t)) return false;
    for (int k = 0; k < 3; ++k)
      if (t[k] != v) by_other[t[k]].push_back(i);
  }
  UnionFind uf(fs.size());
  for (const auto& [x, list] : by_other) {
    if (list.size() > 2) return false;
    if (list.size() == 2) uf.unite(static_cast<uint32_t>(list[0]), static_cast<uint32_t>(list[1]));
  }
  for (std::size_t i = 1; i < fs.size(); ++i)
    if (uf.find(static_cast<uint32_t>(i)) != uf.find(0)) return false;
  return true;
}

// Merges coincident vertex copies back into the lowest id where the merged umbrella is a single
// manifold fan (typically after a fill joined the fans that a split had separated). The faces
// re-pointed go into `scope`; true when there were any.
bool reweld_coincident(Work& w, Scope& scope) {
  auto groups = coincident_groups(w);
  if (groups.empty()) return false;
  bool rewelded = false;
  VertexFaces vf;
  vf.build(w);
  for (const auto& g : groups) {
    const uint32_t target = g[0];
    for (std::size_t k = 1; k < g.size(); ++k) {
      const uint32_t c = g[k];
      std::vector<uint32_t> fs;
      for (uint32_t x = vf.offset[target]; x < vf.offset[target + 1]; ++x)
        if (w.alive[vf.faces[x]]) fs.push_back(vf.faces[x]);
      std::vector<uint32_t> moved;
      for (uint32_t x = vf.offset[c]; x < vf.offset[c + 1]; ++x)
        if (w.alive[vf.faces[x]]) moved.push_back(vf.faces[x]);
      // Tentatively rewrite, test, and undo when the umbrella would not be manifold.
      std::vector<std::pair<std::size_t, uint32_t>> undo;
      for (uint32_t f : moved)
        for (int i = 0; i < 3; ++i)
          if (w.T[3 * std::size_t(f) + i] == c) {
            undo.push_back({3 * std::size_t(f) + i, c});
            w.T[3 * std::size_t(f) + i] = target;
          }
      fs.insert(fs.end(), moved.begin(), moved.end());
      if (!single_manifold_fan(w, target, fs)) {
        for (auto [i, old] : undo) w.T[i] = old;
        continue;
      }
      for (uint32_t f : moved) scope.mark_face(w, f);
      rewelded = true;
      vf.build(w);  // adjacency changed; groups are small and rare, so rebuilding is cheap enough
      // Native half-edges at the copy now start or end at the target.
      std::vector<uint64_t> renamed;
      for (auto it = w.native.begin(); it != w.native.end();) {
        const uint32_t a = uint32_t(*it >> 32), b = uint32_t(*it);
        if (a != c && b != c) {
          ++it;
          continue;
        }
        renamed.push_back(directed_key(a == c ? target : a, b == c ? target : b));
        it = w.native.erase(it);
      }
      w.native.insert(renamed.begin(), renamed.end());
    }
  }
  return rewelded;
}

// An open-addressed set of cell keys (the cells are few: those of a few patches).
class CellSet {
 public:
  explicit CellSet(std::size_t n) {
    while (capacity_ < 2 * n) capacity_ <<= 1;
    slots_.assign(capacity_, kEmpty);
  }
  void insert(uint64_t k) {
    if (k == kEmpty) {  // the one key that cannot be stored in a slot
      spill_ = true;
      return;
    }
    std::size_t i = slot(k);
    while (slots_[i] != kEmpty && slots_[i] != k) i = (i + 1) & (capacity_ - 1);
    slots_[i] = k;
  }
  bool contains(uint64_t k) const {
    if (k == kEmpty) return spill_;
    for (std::size_t i = slot(k);; i = (i + 1) & (capacity_ - 1)) {
      if (slots_[i] == k) return true;
      if (slots_[i] == kEmpty) return false;
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);
  std::size_t slot(uint64_t k) const { return static_cast<std::size_t>((k * 0x9e3779b97f4a7c15ull) >> 20) & (capacity_ - 1); }
  std::size_t capacity_ = 16;
  std::vector<uint64_t> slots_;
  bool spill_ = false;
};

struct Box {
  double lo[3], hi[3];
};

Box face_box(const Work& w, std::size_t f) {
  Box b;
  for (int c = 0; c < 3; ++c) {
    b.lo[c] = b.hi[c] = w.pos(w.T[3 * f])[c];
    for (int k = 1; k < 3; ++k) {
      const double x = w.pos(w.T[3 * f + k])[c];
      b.lo[c] = std::min(b.lo[c], x), b.hi[c] = std::max(b.hi[c], x);
    }
  }
  return b;
}

bool boxes_overlap(const Box& a, const Box& b) {
  for (int c = 0; c < 3; ++c)
    if (a.hi[c] < b.lo[c] || b.hi[c] < a.lo[c]) return false;
  return true;
}

// The alive faces whose boxes overlap a fresh face's box (and the fresh faces), found on a
// uniform grid over the fresh boxes (cell = their largest extent, so each spans <= 8 cells).
// Cells by integer index; any monotone rounding works, as long as boxes and faces use the same.
class FreshNeighbourhood {
 public:
  explicit FreshNeighbourhood(Work& w) : w_(w), take_(w.nf(), 0) {}

  /// Per face: 1 when it is to be searched. Empty when no alive face is fresh.
  std::vector<uint8_t> faces_near(const std::vector<uint8_t>& fresh) {
    if (!collect_fresh_boxes(fresh)) return {};
    // With cells at least as large as every face, a face whose box meets an occupied cell has
    // each corner within a cell of it (two, for rounding): the faces with a corner farther away,
    // nearly all of them, are skipped by a byte per vertex instead of reading their positions.
    // Not when some face is far larger than the patches (it would make every cell huge).
    if (w_.face_extent_bound < 0) w_.face_extent_bound = largest_face_extent();
    by_vertex_ = w_.face_extent_bound <= 8 * cell_;
    if (by_vertex_) cell_ = std::max(cell_, w_.face_extent_bound);
    inv_ = 1.0 / cell_;
    index_cells();
    if (by_vertex_) flag_near_vertices();
    take_overlapping_faces();
    return std::move(take_);
  }

 private:
  int64_t index(double x) const {  // clamped (still monotone) so that no cast overflows
    return static_cast<int64_t>(std::clamp(std::floor(x * inv_), -0x1p62, 0x1p62));
  }
  static uint64_t key(int64_t i, int64_t j, int64_t k) {
    return (uint64_t(i) * 73856093u) ^ (uint64_t(j) * 19349663u) ^ (uint64_t(k) * 83492791u);
  }

  // The fresh alive faces' boxes (taken), and the cell size: their largest extent.
  bool collect_fresh_boxes(const std::vector<uint8_t>& fresh) {
    for (std::size_t f = 0; f < w_.nf(); ++f)
      if (w_.alive[f] && f < fresh.size() && fresh[f]) {
        boxes_.push_back(face_box(w_, f));
        take_[f] = 1;
        for (int c = 0; c < 3; ++c) cell_ = std::max(cell_, boxes_.back().hi[c] - boxes_.back().lo[c]);
      }
    if (boxes_.empty()) return false;
    if (!(cell_ > 0)) cell_ = 1;
    return true;
  }

  double largest_face_extent() const {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, w_.nf(), 1 << 15), 0.0,
        [&](const tbb::blocked_range<std::size_t>& r, double m) {
          for (std::size_t f = r.begin(); f != r.end(); ++f)
            if (w_.alive[f]) m = std::max(m, w_.face_extent(f));
          return m;
        },
        [](double a, double b) { return std::max(a, b); });
  }

  // As a sorted array of (cell, box) and an open-addressed set of the occupied cells: the faces
  // far from every patch, nearly all of them, cost a few probes of a small table (a hashed
  // multimap lookup per cell made this scan most of a later iteration's time).
  void index_cells() {
    for (uint32_t i = 0; i < boxes_.size(); ++i) {
      const Box& b = boxes_[i];
      for (int64_t x = index(b.lo[0]); x <= index(b.hi[0]); ++x)
        for (int64_t y = index(b.lo[1]); y <= index(b.hi[1]); ++y)
          for (int64_t z = index(b.lo[2]); z <= index(b.hi[2]); ++z) cells_.push_back({key(x, y, z), i});
    }
    std::sort(cells_.begin(), cells_.end());
    occupied_ = CellSet(cells_.size());
    for (const CellBox& c : cells_) occupied_.insert(c.cell);
  }

  // Per vertex: 1 when its cell is within kReach cells of a fresh box.
  void flag_near_vertices() {
    constexpr int64_t kReach = 2;
    std::vector<uint64_t> around;
    for (const Box& b : boxes_)
      for (int64_t x = index(b.lo[0]) - kReach; x <= index(b.hi[0]) + kReach; ++x)
        for (int64_t y = index(b.lo[1]) - kReach; y <= index(b.hi[1]) + kReach; ++y)
          for (int64_t z = index(b.lo[2]) - kReach; z <= index(b.hi[2]) + kReach; ++z) around.push_back(key(x, y, z));
    std::sort(around.begin(), around.end());
    around.erase(std::unique(around.begin(), around.end()), around.end());
    CellSet reach(around.size());
    for (uint64_t k : around) reach.insert(k);
    near_.assign(w_.nv(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, w_.nv(), 1 << 15), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t v = r.begin(); v != r.end(); ++v) {
        const double* p = w_.pos(static_cast<uint32_t>(v));
        near_[v] = reach.contains(key(index(p[0]), index(p[1]), index(p[2])));
      }
    });
  }

  // Every face against the grid: read-only lookups, each face writes its own flag.
  void take_overlapping_faces() {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, w_.nf(), 16384), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t f = r.begin(); f != r.end(); ++f) {
        if (!w_.alive[f] || take_[f]) continue;
        if (by_vertex_ && !(near_[w_.T[3 * f]] && near_[w_.T[3 * f + 1]] && near_[w_.T[3 * f + 2]])) continue;
        const Box b = face_box(w_, f);
        const double span = std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
        if (span > 8 * cell_) {  // a face much larger than the patches: check it rather than walk cells
          take_[f] = 1;
          continue;
        }
        take_[f] = meets_a_fresh_box(b);
      }
    });
  }

  bool meets_a_fresh_box(const Box& b) const {
    const int64_t x0 = index(b.lo[0]), x1 = index(b.hi[0]), y0 = index(b.lo[1]), y1 = index(b.hi[1]),
                  z0 = index(b.lo[2]), z1 = index(b.hi[2]);
    for (int64_t x = x0; x <= x1; ++x)
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t z = z0; z <= z1; ++z) {
          const uint64_t k = key(x, y, z);
          if (!occupied_.contains(k)) continue;
          for (auto it = std::lower_bound(cells_.begin(), cells_.end(), CellBox{k, 0}); it != cells_.end() && it->cell == k;
               ++it)
            if (boxes_overlap(b, boxes_[it->box])) return true;
        }
    return false;
  }

  struct CellBox {
    uint64_t cell;
    uint32_t box;
    bool operator<(const CellBox& o) const { return cell != o.cell ? cell < o.cell : box < o.box; }
  };

  Work& w_;
  std::vector<uint8_t> take_;
  std::vector<Box> boxes_;
  double cell_ = 0, inv_ = 1;
  bool by_vertex_ = false;
  std::vector<CellBox> cells_;
  CellSet occupied_{0};
  std::vector<uint8_t> near_;
};

// Self-intersecting pairs among alive faces, as face ids of `w`, with at least one face marked in
// `fresh` (all pairs when `fresh` is empty). The other pairs were decided by an earlier search,
// and removing faces cannot create an intersection: only the fresh faces and the alive faces
// whose boxes overlap theirs are searched.
std::vector<std::pair<uint32_t, uint32_t>> intersecting_pairs(Work& w, const std::vector<uint8_t>& fresh) {
  const bool everything = fresh.empty();
  auto is_fresh = [&](std::size_t f) { return f < fresh.size() && fresh[f]; };
  std::vector<uint8_t> take;
  if (!everything) {
    take = FreshNeighbourhood(w).faces_near(fresh);
    if (take.empty()) return {};
  }
  // The searched faces as a mesh of their own (id: its face -> w's face).
  IndexedMesh m;
  std::vector<uint32_t> id, vmap(w.nv(), kNoVertex);
  for (std::size_t f = 0; f < w.nf(); ++f) {
    if (!w.alive[f] || (!everything && !take[f])) continue;
    for (int k = 0; k < 3; ++k) {
      uint32_t& v = vmap[w.T[3 * f + k]];
      if (v == kNoVertex) {
        v = static_cast<uint32_t>(m.positions.size() / 3);
        m.positions.insert(m.positions.end(), w.pos(w.T[3 * f + k]), w.pos(w.T[3 * f + k]) + 3);
      }
      m.triangles.push_back(v);
    }
    id.push_back(static_cast<uint32_t>(f));
  }
  auto r = find_self_intersections(m);
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (auto [a, b] : r.pairs)
    if (everything || is_fresh(id[a]) || is_fresh(id[b])) out.push_back({id[a], id[b]});
  return out;
}

using DirectedEdges = std::vector<std::pair<uint32_t, uint32_t>>;

// The fill graph's edges at the scope's vertices (see the file comment), sorted, each once:
// reversed non-native boundary half-edges and native half-edges no alive face has any more.
DirectedEdges fill_graph(const Work& w, const Scope& scope, const EdgeMap& em) {
  const auto& e = em.entries();
  DirectedEdges g;
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i != 1) return;
    const uint32_t h = e[i].he, a = w.T[h], b = w.T[next_corner(h)];
    if (!scope.has(a) && !scope.has(b)) return;  // its other faces may be outside the scope
    if (!w.native.count(directed_key(a, b))) g.push_back({b, a});
  });
  for (uint64_t k : w.native) {
    const uint32_t a = uint32_t(k >> 32), b = uint32_t(k);
    if (!scope.has(a) && !scope.has(b)) continue;  // untouched since the last check: still there
    auto [lo, hi] = em.find(a, b);
    bool present = false;
    for (std::size_t x = lo; x < hi; ++x) present |= w.T[e[x].he] == a;
    if (!present) g.push_back({a, b});
  }
  std::sort(g.begin(), g.end());
  g.erase(std::unique(g.begin(), g.end()), g.end());
  return g;
}

// Walks the fill graph into simple cycles; what is left of a walk that found no way on goes into
// `open_chains`.
void walk_cycles(const DirectedEdges& g, std::vector<std::vector<uint32_t>>& cycles,
                 std::vector<std::vector<uint32_t>>& open_chains) {
  std::vector<uint8_t> used(g.size(), 0);
  auto next_out = [&](uint32_t v) -> std::size_t {
    auto it = std::lower_bound(g.begin(), g.end(), std::make_pair(v, 0u));
    for (; it != g.end() && it->first == v; ++it)
      if (!used[it - g.begin()]) return static_cast<std::size_t>(it - g.begin());
    return g.size();
  };
  std::vector<uint32_t> path;
  std::unordered_map<uint32_t, std::size_t> at;  // vertex -> position on the current path
  for (std::size_t s = 0; s < g.size(); ++s) {
    if (used[s]) continue;
    path.assign(1, g[s].first);
    at.clear();
    at[g[s].first] = 0;
    std::size_t edge = s;
    while (edge < g.size()) {
      used[edge] = 1;
      const uint32_t v = g[edge].second;
      auto hit = at.find(v);
      if (hit != at.end()) {
        // Closed a simple cycle: path[p..] back to v. Keep walking from v for the rest.
        const std::size_t p = hit->second;
        cycles.emplace_back(path.begin() + p, path.end());
        for (std::size_t k = p + 1; k < path.size(); ++k) at.erase(path[k]);
        path.resize(p + 1);
      } else {
        at[v] = path.size();
        path.push_back(v);
      }
      edge = next_out(path.back());
    }
    if (path.size() > 1) open_chains.push_back(path);
  }
}

// An open chain ends at a vertex with no way on. Where it ends at one of several coincident
// copies of a vertex (a split made them) and another chain starts at another copy (or it closes
// on itself there), the outline passes that point once through each fan: the chains are joined
// there, at the lowest id, and the next iteration welds the copies back once the patch makes
// their umbrella one fan (reweld_coincident). (bun_zipper_res3.ply: a 22-edge created hole ran
// through two such points and stayed open.) Any other open chain is not a hole outline: the
// faces around that hole disagree on orientation (seen on crude decimations with folds), so no
// patch can be oriented consistently with all of them. It stays in `open_chains`.
void join_chains_at_copies(Work& w, std::vector<std::vector<uint32_t>>& cycles,
                           std::vector<std::vector<uint32_t>>& open_chains) {
  auto same_point = [&](uint32_t a, uint32_t b) {
    if (a == b) return true;
    if (w.base[a] != w.base[b]) return false;
    const double *p = w.pos(a), *q = w.pos(b);
    return p[0] == q[0] && p[1] == q[1] && p[2] == q[2];
  };
  // A removed native edge at the dropped copy comes back at the kept one: it is renamed so.
  auto rename_native = [&](uint32_t from, uint32_t to, uint32_t nfrom, uint32_t nto) {
    if (from == nfrom && to == nto) return;
    if (w.native.erase(directed_key(from, to))) w.native.insert(directed_key(nfrom, nto));
  };
  for (bool joined = true; joined;) {
    joined = false;
    for (std::size_t i = 0; i < open_chains.size() && !joined; ++i) {
      std::vector<uint32_t>& a = open_chains[i];
      if (a.size() > 3 && same_point(a.back(), a.front())) {  // closes on itself
        const uint32_t c = std::min(a.front(), a.back());
        rename_native(a[a.size() - 2], a.back(), a[a.size() - 2], c);
        rename_native(a[0], a[1], c, a[1]);
        a.front() = c;
        a.pop_back();
        cycles.push_back(std::move(a));
        open_chains.erase(open_chains.begin() + static_cast<std::ptrdiff_t>(i));
        joined = true;
        break;
      }
      for (std::size_t j = 0; j < open_chains.size(); ++j) {
        if (j == i || !same_point(a.back(), open_chains[j].front())) continue;
        std::vector<uint32_t> b = std::move(open_chains[j]);
        const uint32_t c = std::min(a.back(), b.front());
        rename_native(a[a.size() - 2], a.back(), a[a.size() - 2], c);
        rename_native(b[0], b[1], c, b[1]);
        a.back() = c;
        a.insert(a.end(), b.begin() + 1, b.end());
        open_chains.erase(open_chains.begin() + static_cast<std::ptrdiff_t>(j));
        joined = true;
        break;
      }
    }
  }
}

// A cycle made only of removed native edges is the rim of a native hole that the removed region
// surrounded completely: that region is a ring, not a disk. It is joined to the nearest other
// cycle by a bridge (the polygon runs outer ... a, rim ..., a, outer ...), so one patch fills the
// ring and the native rim comes back as boundary edges. A bridged rim is left empty.
void bridge_native_rims(const Work& w, std::vector<std::vector<uint32_t>>& cycles) {
  auto is_native_rim = [&](const std::vector<uint32_t>& c) {
    for (std::size_t i = 0; i < c.size(); ++i)
      if (!w.native.count(directed_key(c[i], c[(i + 1) % c.size()]))) return false;
    return true;
  };
  std::vector<uint8_t> rim(cycles.size());
  for (std::size_t i = 0; i < cycles.size(); ++i) rim[i] = is_native_rim(cycles[i]);
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    if (!rim[i]) continue;
    double best = INFINITY;
    std::size_t bo = cycles.size(), bk = 0, bj = 0;
    for (std::size_t o = 0; o < cycles.size(); ++o) {
      if (rim[o] || cycles[o].size() < 3) continue;
      for (std::size_t k = 0; k < cycles[o].size(); ++k)
        for (std::size_t j = 0; j < cycles[i].size(); ++j) {
          const double *a = w.pos(cycles[o][k]), *b = w.pos(cycles[i][j]);
          const double d = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
          if (d < best) best = d, bo = o, bk = k, bj = j;
        }
    }
    if (bo == cycles.size()) continue;  // nothing to bridge to: leave the rim open, verify reports it
    const auto& in = cycles[i];
    auto& out = cycles[bo];
    std::vector<uint32_t> merged(out.begin(), out.begin() + bk + 1);
    for (std::size_t j = 0; j <= in.size(); ++j) merged.push_back(in[(bj + j) % in.size()]);
    merged.insert(merged.end(), out.begin() + bk, out.end());
    out = std::move(merged);
    cycles[i].clear();
  }
}

// Fills the outline of one created hole: a Liepa triangulation, refined to the surrounding
// scale when the options ask for it. `em` and `vf` describe the faces at the scope's vertices as
// they were before this round of patches.
class HolePatcher {
 public:
  HolePatcher(Work& w, const CleanOptions& opt, CleanIteration& ci, const EdgeMap& em, const VertexFaces& vf)
      : w_(w), opt_(opt), ci_(ci), em_(em), vf_(vf) {}

  /// False when the cycle could not be triangulated (it stays open).
  bool patch(const std::vector<uint32_t>& cycle) {
    if (cycle.size() < 3) return false;
    HoleLoop loop;
    loop.vertices = cycle;
    for (std::size_t i = 0; i < cycle.size(); ++i)
      loop.opposite.push_back(opposite_of(cycle[i], cycle[(i + 1) % cycle.size()]));
    const DirectedEdges mesh_edges = edges_between(cycle);
    auto tris = triangulate_hole(w_.P.data(), loop, opt_.fill, &mesh_edges);
    if (tris.empty()) return false;
    if (opt_.refine) tris = refine(cycle, tris);
    for (const auto& t : tris) {
      w_.add_face(t[0], t[1], t[2], true);
      ++ci_.faces_added;
    }
    ++ci_.holes_filled;
    return true;
  }

 private:
  // The third corner of the face that has a -> b, or kNoVertex.
  uint32_t opposite_of(uint32_t a, uint32_t b) const {
    const auto& e = em_.entries();
    auto [lo, hi] = em_.find(a, b);
    for (std::size_t x = lo; x < hi; ++x)
      if (w_.T[e[x].he] == b) return w_.T[prev_corner(e[x].he)];
    return kNoVertex;
  }

  // Existing edges between loop vertices (e.g. a native edge next to the hole): a patch chord
  // there would close a native boundary edge or make an edge non-manifold.
  DirectedEdges edges_between(const std::vector<uint32_t>& cycle) const {
    DirectedEdges mesh_edges;
    std::unordered_set<uint32_t> on_loop(cycle.begin(), cycle.end());
    for (uint32_t v : on_loop)
      for (uint32_t x = vf_.offset[v]; x < vf_.offset[v + 1]; ++x) {
        const uint32_t* t = &w_.T[3 * std::size_t(vf_.faces[x])];
        for (int k = 0; k < 3; ++k)
          if (t[k] > v && on_loop.count(t[k])) mesh_edges.push_back({v, t[k]});
      }
    return mesh_edges;
  }

  // Liepa's refinement of the patch `tris`; new vertices take the loop's mean colour, quality and
  // attributes (blend_items).
  std::vector<std::array<uint32_t, 3>> refine(const std::vector<uint32_t>& cycle,
                                              const std::vector<std::array<uint32_t, 3>>& tris) {
    // Scale of a loop vertex: the mean length of its edges in the surrounding mesh.
    std::vector<double> scale(cycle.size(), 0.0);
    double color[4] = {0, 0, 0, 0}, quality = 0;
    for (std::size_t i = 0; i < cycle.size(); ++i) {
      const uint32_t v = cycle[i];
      scale[i] = mean_edge_length(v);  // 0: refine_patch uses the mean of the others
      if (!w_.C.empty())
        for (int c = 0; c < 4; ++c) color[c] += w_.C[4 * std::size_t(v) + c];
      if (!w_.Q.empty()) quality += w_.Q[v];
    }
    // A region of n outline edges at the surrounding scale needs about n^2 / 11 vertices inside
    // (a disk); more means the outline is far coarser than the scale around it, e.g. a removed
    // spike whose far corner is on the outline. Refining that to the scale would make a patch
    // of up to max_new_vertices the size of the spike, which meets the surface the spike met,
    // again and larger each iteration (seen: 20x20 grid, one vertex moved 1e3 away: 11K new
    // vertices, then 156K intersecting pairs and 1 GB by the third iteration).
    PatchRefineOptions refine_options = opt_.refine_options;
    const uint64_t n = cycle.size();
    refine_options.max_new_vertices =
        static_cast<uint32_t>(std::min<uint64_t>(refine_options.max_new_vertices, std::max<uint64_t>(64, n * n)));
    const RefinedPatch rp = refine_patch(w_.P.data(), static_cast<uint32_t>(w_.nv()), cycle, scale, tris, refine_options);
    uint8_t rgba[4];
    for (int c = 0; c < 4; ++c) rgba[c] = static_cast<uint8_t>(std::lround(color[c] / double(cycle.size())));
    std::vector<uint8_t> attributes;  // the loop's blend (blend_items), as colour and quality
    if (w_.input_attributes) {
      std::vector<const uint8_t*> from;
      for (uint32_t v : cycle) from.push_back(w_.attributes_of(v));
      attributes.resize(w_.made.stride);
      blend_items(w_.made, from.data(), from.size(), attributes.data());
    }
    for (std::size_t k = 0; k < rp.new_positions.size() / 3; ++k) {
      w_.add_vertex(&rp.new_positions[3 * k], rgba, static_cast<float>(quality / double(cycle.size())),
                    attributes.empty() ? nullptr : attributes.data());
      ++ci_.vertices_added;
    }
    return rp.triangles;
  }

  // The mean length of v's edges over its faces (each edge once per face), 0 without faces.
  double mean_edge_length(uint32_t v) const {
    double sum = 0;
    int n = 0;
    for (uint32_t x = vf_.offset[v]; x < vf_.offset[v + 1]; ++x) {
      const uint32_t* t = &w_.T[3 * std::size_t(vf_.faces[x])];
      for (int k = 0; k < 3; ++k) {
        if (t[k] == v) continue;
        const double *a = w_.pos(v), *b = w_.pos(t[k]);
        sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        ++n;
      }
    }
    return n ? sum / n : 0.0;
  }

  Work& w_;
  const CleanOptions& opt_;
  CleanIteration& ci_;
  const EdgeMap& em_;
  const VertexFaces& vf_;
};

// Closes every cycle of the fill graph (see the file comment) at the scope's vertices (every
// created hole has its outline there). Returns the number of holes filled; the vertices of the
// outlines left open go into `left_open`.
// `whole`: with an all-faces scope, the edge map of the faces alive earlier in the iteration (it
// only removed faces since), used instead of building one.
uint64_t fill_created_holes(Work& w, const CleanOptions& opt, CleanIteration& ci, const Scope& scope, Scope& left_open,
                            EdgeMap* whole) {
  const std::vector<uint8_t> in_scope = scope.faces(w);
  EdgeMap built;
  if (whole && scope.all) whole->drop_dead(w.alive);
  else built.build(w.T, &in_scope);
  const EdgeMap& em = whole && scope.all ? *whole : built;
  const DirectedEdges g = fill_graph(w, scope, em);
  if (g.empty()) return 0;
  VertexFaces vf;
  vf.build(w, &in_scope);

  std::vector<std::vector<uint32_t>> cycles, open_chains;
  walk_cycles(g, cycles, open_chains);
  join_chains_at_copies(w, cycles, open_chains);
  for (const auto& c : open_chains)
    for (uint32_t v : c) left_open.mark(v);
  bridge_native_rims(w, cycles);
  HolePatcher patcher(w, opt, ci, em, vf);
  for (const auto& c : cycles)
    if (!c.empty() && !patcher.patch(c))
      for (uint32_t v : c) left_open.mark(v);
  return ci.holes_filled;
}

}  // namespace

void defer_with_rings(Work& w, std::vector<uint32_t> seeds) {
  if (seeds.empty()) return;
  VertexFaces vf;
  vf.build(w);
  for (int ring = 0; ring < 3 && !seeds.empty(); ++ring) {
    std::vector<uint32_t> next;
    for (uint32_t f : seeds) {
      if (w.is_frozen(f) || (f < w.deferred.size() && w.deferred[f])) continue;
      w.defer(f);
      if (ring == 2) continue;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = w.T[3 * std::size_t(f) + k];
        for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x) next.push_back(vf.faces[x]);
      }
    }
    seeds.swap(next);
  }
}

namespace {

using FacePairs = std::vector<std::pair<uint32_t, uint32_t>>;

// What one iteration of the loop finds and removes, step by step.
struct LoopIteration {
  uint32_t iter = 0;
  std::chrono::steady_clock::time_point t0;
  CleanIteration ci;
  bool patches_searched = false;  // the last fill's patches were searched first
  FacePairs patch_pairs;          // the pairs that search found
  std::vector<uint32_t> ring_seeds, edge_seeds, plain;  // removed with their vertex ring, edge ring, alone
  std::vector<uint32_t> nm_dropped;                     // dropped by resolve_nonmanifold_edges
  bool rewelded = false;
  EdgeMap whole;  // with a whole-mesh scope: the alive faces' edges (it only loses faces until the fill)
  FacePairs pairs;
  VertexFaces vf;  // built only when something was found
  Scope next;      // what the next iteration checks
};

// The loop of stage 5 (see the file comment), one member per step of an iteration.
class CleanLoop {
 public:
  CleanLoop(Work& w, const CleanOptions& opt, CleanLog& log, EdgeMap* alive_edges)
      : w_(w), opt_(opt), log_(log), alive_edges_(alive_edges) {}

  void run() {
    for (uint32_t iter = 1; iter <= opt_.max_iterations; ++iter) {
      LoopIteration it;
      it.iter = iter;
      it.t0 = std::chrono::steady_clock::now();
      it.ci.index = iter;
      if (undo_diverging_fill(it)) break;
      keep_largest_component(w_, &log_.removed_components);
      find_degenerate_faces(it);
      find_topology_defects(it);
      find_intersections(it);
      // Faces around each vertex, for the rings and the blocked test: only when something was
      // found (the last iteration never finds anything, and this is a pass over every face).
      if (!it.pairs.empty() || !it.ring_seeds.empty() || !it.plain.empty()) it.vf.build(w_);
      if (w_.defer_blocked && !w_.frozen.empty()) defer_blocked_defects(it);
      seed_pairs(it);
      remove_marked(it, marked_for_removal(it));
      fill(it);
      // Defects only frozen faces could resolve are found again and again: an iteration that
      // changed nothing ends the loop (without frozen faces every defect found removes a face).
      if (it.ci.faces_removed == 0 && it.ci.holes_filled == 0) break;
    }
    keep_largest_component(w_, &log_.removed_components);
  }

 private:
  // The last fill's patches, searched first: when they meet the surface in more pairs than the
  // defects they replaced, the loop is not converging (a patch over a removed spike lies where
  // the spike lay, and refilling what it meets only grows it). That fill is undone, its holes stay
  // open (the verification reports them) and the loop stops (true). Otherwise these pairs are the
  // iteration's (re-decided at its intersection step; nothing in between adds a face).
  bool undo_diverging_fill(LoopIteration& it) {
    it.patches_searched = it.iter > 1 && fresh_from_ < w_.nf();
    if (!it.patches_searched) return false;
    std::vector<uint8_t> fresh(w_.nf(), 0);
    std::fill(fresh.begin() + fresh_from_, fresh.end(), 1);
    it.patch_pairs = intersecting_pairs(w_, fresh);
    const CleanIteration& last = log_.iterations.back();
    if (it.patch_pairs.size() <= last.intersecting_pairs) return false;
    for (std::size_t f = fresh_from_; f < w_.nf(); ++f)
      if (w_.alive[f]) w_.kill(f), ++it.ci.faces_undone;
    it.ci.intersecting_pairs = it.patch_pairs.size();
    log_.created_holes_filled -= last.holes_filled;
    log_.filled_faces -= last.faces_added;
    log_.filled_vertices -= last.vertices_added;
    it.ci.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - it.t0).count();
    log_.iterations.push_back(it.ci);
    return true;
  }

  // a. Degenerate faces: removed with their vertex ring, so the hole's outline is not degenerate.
  void find_degenerate_faces(LoopIteration& it) {
    for (std::size_t f = scope_.all ? 0 : fresh_from_; f < w_.nf(); ++f)
      if (w_.alive[f] && is_degenerate(w_, f)) it.ring_seeds.push_back(static_cast<uint32_t>(f));
    it.ci.degenerate_faces = it.ring_seeds.size();
  }

  // Topology: duplicates, non-manifold edges and vertices. Over the whole mesh one edge map
  // serves every step of the iteration: from here on it only removes faces until the fill.
  void find_topology_defects(LoopIteration& it) {
    // Copies at one point that the last fills joined into one umbrella become one vertex again.
    it.rewelded = reweld_coincident(w_, scope_);
    if (scope_.all) {
      if (it.iter == 1 && alive_edges_ && !it.rewelded) {
        it.whole = std::move(*alive_edges_);
        it.whole.drop_dead(w_.alive);
      } else {
        it.whole.build(w_.T, &w_.alive);
      }
      it.plain = duplicate_faces(w_, it.whole, scope_);
    } else {
      const std::vector<uint8_t> in_scope = scope_.faces(w_);
      EdgeMap em;
      em.build(w_.T, &in_scope);
      it.plain = duplicate_faces(w_, em, scope_);
    }
    resolve_nonmanifold_edges(w_, &it.nm_dropped, scope_.all ? nullptr : &scope_, scope_.all ? &it.whole : nullptr);
    auto nmv = nonmanifold_vertex_faces(w_, scope_);
    it.ci.topology_defects = it.plain.size() + it.nm_dropped.size() + nmv.size();
    it.plain.insert(it.plain.end(), nmv.begin(), nmv.end());
  }

  // b. Self-intersections: the input's pairs first, the last patches' later.
  void find_intersections(LoopIteration& it) {
    FacePairs& pairs = it.pairs;
    if (it.iter == 1 && w_.await_input_pairs) w_.await_input_pairs();
    if (it.iter == 1 && w_.have_input_pairs) {
      // The input's search stands for untouched faces: welding only adds shared vertices (which
      // can only turn an improper pair proper), so re-decide the input's pairs and search again
      // only around faces re-pointed by splits and snapping.
      still_intersecting(w_.input_pairs, pairs);
      std::vector<uint8_t> touched = w_.touched;
      if (std::find(touched.begin(), touched.end(), 1) != touched.end())
        for (auto pr : intersecting_pairs(w_, touched)) pairs.push_back(pr);
      std::sort(pairs.begin(), pairs.end());
      pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    } else if (it.patches_searched) {
      // Faces may have gone and copies been welded since (which only makes pairs proper).
      still_intersecting(it.patch_pairs, pairs);
    } else if (it.iter == 1) {
      pairs = intersecting_pairs(w_, {});
    }  // else nothing new since the last search
    it.ci.intersecting_pairs = pairs.size();
  }

  // Appends to `out` the pairs of `in` whose faces are both alive and still meet improperly.
  void still_intersecting(const FacePairs& in, FacePairs& out) const {
    for (auto [a, b] : in)
      if (w_.alive[a] && w_.alive[b] &&
          faces_intersect_improperly(w_.P.data(), &w_.T[3 * std::size_t(a)], &w_.T[3 * std::size_t(b)]))
        out.push_back({a, b});
  }

  // In a cluster, a defect whose removal would reach a frozen face (the cluster's border) cannot
  // be removed whole here: a patch refilled against what it could not change meets it again. It
  // goes to the border band as it is, with two more vertex rings so the band has room to remove
  // all of it (a spike's fan, say). Same for a degenerate face there.
  void defer_blocked_defects(LoopIteration& it) {
    const VertexFaces& vf = it.vf;
    auto blocked = [&](uint32_t f) {
      if (w_.is_frozen(f)) return true;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = w_.T[3 * std::size_t(f) + k];
        for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x)
          if (w_.is_frozen(vf.faces[x])) return true;
      }
      return false;
    };
    std::vector<uint32_t> seeds;
    FacePairs free_pairs;
    for (auto [a, b] : it.pairs)
      if (blocked(a) || blocked(b)) seeds.push_back(a), seeds.push_back(b);
      else free_pairs.push_back({a, b});
    it.pairs.swap(free_pairs);
    std::vector<uint32_t> free_degenerate, free_plain;
    for (uint32_t f : it.ring_seeds) (blocked(f) ? seeds : free_degenerate).push_back(f);
    it.ring_seeds.swap(free_degenerate);
    for (uint32_t f : it.plain) (blocked(f) ? seeds : free_plain).push_back(f);
    it.plain.swap(free_plain);
    defer_with_rings(w_, std::move(seeds));
  }

  // Both faces of each pair, with their edge neighbours the first time and their vertex ring
  // later, so a patch that keeps meeting the surface gets more room. A frozen seed cannot go, so
  // removing its neighbours would only be refilled next time: such defects are left to the pass
  // that owns the face (the border band).
  void seed_pairs(LoopIteration& it) {
    for (auto [a, b] : it.pairs) {
      (it.iter == 1 ? it.edge_seeds : it.ring_seeds).push_back(a);
      (it.iter == 1 ? it.edge_seeds : it.ring_seeds).push_back(b);
    }
    if (!w_.frozen.empty()) {
      auto drop_frozen = [&](std::vector<uint32_t>& v) {
        v.erase(std::remove_if(v.begin(), v.end(), [&](uint32_t f) { return w_.is_frozen(f); }), v.end());
      };
      drop_frozen(it.plain);
      drop_frozen(it.ring_seeds);
      drop_frozen(it.edge_seeds);
    }
  }

  // Per face: 1 when a seed or a seed's ring.
  std::vector<uint8_t> marked_for_removal(LoopIteration& it) const {
    const VertexFaces& vf = it.vf;
    std::vector<uint8_t> remove(w_.nf(), 0);
    for (uint32_t f : it.plain) remove[f] = 1;
    for (uint32_t f : it.ring_seeds) {
      remove[f] = 1;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = w_.T[3 * f + k];
        for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x) remove[vf.faces[x]] = 1;
      }
    }
    if (!it.edge_seeds.empty()) {
      EdgeMap built;  // (the whole map may still list faces dropped since: they are not alive)
      if (!scope_.all) built.build(w_.T, &w_.alive);
      const EdgeMap& em = scope_.all ? it.whole : built;
      for (uint32_t f : it.edge_seeds) {
        remove[f] = 1;
        for (int k = 0; k < 3; ++k) {
          auto [lo, hi] = em.find(w_.T[3 * f + k], w_.T[3 * f + (k + 1) % 3]);
          for (std::size_t x = lo; x < hi; ++x) remove[em.entries()[x].he / 3] = 1;
        }
      }
    }
    return remove;
  }

  // Kills the marked faces that are alive and not frozen; they and the faces the non-manifold
  // edges dropped are what the next iteration checks.
  void remove_marked(LoopIteration& it, const std::vector<uint8_t>& remove) {
    it.next = opt_.local_rechecks ? Scope::none() : Scope();
    for (uint32_t f : it.nm_dropped) it.next.mark_face(w_, f);
    for (std::size_t f = 0; f < w_.nf(); ++f)
      if (remove[f] && w_.alive[f] && !w_.is_frozen(f)) {
        w_.kill(f);
        ++it.ci.faces_removed;
        it.next.mark_face(w_, f);
      }
    it.ci.faces_removed += it.nm_dropped.size();
  }

  // c. Fills what cleaning opened (also holes opened by earlier stages' removals) at this
  // iteration's scope and the faces it removed, then logs the iteration.
  void fill(LoopIteration& it) {
    fresh_from_ = w_.nf();
    Scope fill_scope = scope_;
    if (!fill_scope.all)
      for (std::size_t v = 0; v < it.next.vertex.size(); ++v)
        if (it.next.vertex[v]) fill_scope.mark(static_cast<uint32_t>(v));
    fill_created_holes(w_, opt_, it.ci, fill_scope, it.next, scope_.all ? &it.whole : nullptr);
    for (std::size_t f = fresh_from_; f < w_.nf(); ++f) it.next.mark_face(w_, f);
    scope_ = std::move(it.next);
    it.ci.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - it.t0).count();
    log_.iterations.push_back(it.ci);
    log_.created_holes_filled += it.ci.holes_filled;
    log_.filled_faces += it.ci.faces_added;
    log_.filled_vertices += it.ci.vertices_added;
  }

  Work& w_;
  const CleanOptions& opt_;
  CleanLog& log_;
  EdgeMap* alive_edges_;
  std::size_t fresh_from_ = 0;  // faces from here on were added by the last fill (0: check all)
  // The first iteration checks the whole mesh; each later one only where the previous one
  // removed, added or left open (Scope): vertex positions never change, so a face nothing touched
  // cannot have become degenerate, duplicate or non-manifold.
  Scope scope_;
};

}  // namespace

void run_clean_loop(Work& w, const CleanOptions& opt, CleanLog& log, EdgeMap* alive_edges) {
  CleanLoop(w, opt, log, alive_edges).run();
}

}  // namespace gravifix::clean_detail
