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

// Self-intersecting pairs among alive faces, as face ids of `w`, with at least one face marked in
// `fresh` (all pairs when `fresh` is empty). The other pairs were decided by an earlier search,
// and removing faces cannot create an intersection: only the fresh faces and the alive faces
// whose boxes overlap theirs are searched.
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

std::vector<std::pair<uint32_t, uint32_t>> intersecting_pairs(Work& w, const std::vector<uint8_t>& fresh) {
  struct Box {
    double lo[3], hi[3];
  };
  auto box_of = [&](std::size_t f) {
    Box b;
    for (int c = 0; c < 3; ++c) {
      b.lo[c] = b.hi[c] = w.pos(w.T[3 * f])[c];
      for (int k = 1; k < 3; ++k) {
        const double x = w.pos(w.T[3 * f + k])[c];
        b.lo[c] = std::min(b.lo[c], x), b.hi[c] = std::max(b.hi[c], x);
      }
    }
    return b;
  };
  std::vector<uint8_t> take(w.nf(), 0);
  const bool everything = fresh.empty();
  auto is_fresh = [&](std::size_t f) { return f < fresh.size() && fresh[f]; };
  if (!everything) {
    std::vector<Box> boxes;
    double cell = 0;
    for (std::size_t f = 0; f < w.nf(); ++f)
      if (w.alive[f] && is_fresh(f)) {
        boxes.push_back(box_of(f));
        take[f] = 1;
        for (int c = 0; c < 3; ++c) cell = std::max(cell, boxes.back().hi[c] - boxes.back().lo[c]);
      }
    if (boxes.empty()) return {};
    if (!(cell > 0)) cell = 1;
    // With cells at least as large as every face, a face whose box meets an occupied cell has
    // each corner within a cell of it (two, for rounding): the faces with a corner farther away,
    // nearly all of them, are skipped by a byte per vertex instead of reading their positions.
    // Not when some face is far larger than the patches (it would make every cell huge).
    if (w.face_extent_bound < 0)
      w.face_extent_bound = tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(0, w.nf(), 1 << 15), 0.0,
          [&](const tbb::blocked_range<std::size_t>& r, double m) {
            for (std::size_t f = r.begin(); f != r.end(); ++f)
              if (w.alive[f]) m = std::max(m, w.face_extent(f));
            return m;
          },
          [](double a, double b) { return std::max(a, b); });
    const bool by_vertex = w.face_extent_bound <= 8 * cell;
    if (by_vertex) cell = std::max(cell, w.face_extent_bound);
    // Uniform grid over the fresh boxes (cell = their largest extent, so each spans <= 8 cells).
    // Cells by integer index; any monotone rounding works, as long as boxes and faces use the same.
    const double inv = 1.0 / cell;
    auto index = [inv](double x) {  // clamped (still monotone) so that no cast overflows
      return static_cast<int64_t>(std::clamp(std::floor(x * inv), -0x1p62, 0x1p62));
    };
    auto key = [](int64_t i, int64_t j, int64_t k) {
      return (uint64_t(i) * 73856093u) ^ (uint64_t(j) * 19349663u) ^ (uint64_t(k) * 83492791u);
    };
    // As a sorted array of (cell, box) and an open-addressed set of the occupied cells: the faces
    // far from every patch, nearly all of them, cost a few probes of a small table (a hashed
    // multimap lookup per cell made this scan most of a later iteration's time).
    struct CellBox {
      uint64_t cell;
      uint32_t box;
      bool operator<(const CellBox& o) const { return cell != o.cell ? cell < o.cell : box < o.box; }
    };
    std::vector<CellBox> cells;
    for (uint32_t i = 0; i < boxes.size(); ++i) {
      const Box& b = boxes[i];
      for (int64_t x = index(b.lo[0]); x <= index(b.hi[0]); ++x)
        for (int64_t y = index(b.lo[1]); y <= index(b.hi[1]); ++y)
          for (int64_t z = index(b.lo[2]); z <= index(b.hi[2]); ++z) cells.push_back({key(x, y, z), i});
    }
    std::sort(cells.begin(), cells.end());
    CellSet occupied(cells.size());
    for (const CellBox& c : cells) occupied.insert(c.cell);
    auto is_occupied = [&](uint64_t k) { return occupied.contains(k); };
    std::vector<uint8_t> near;
    if (by_vertex) {
      constexpr int64_t kReach = 2;
      std::vector<uint64_t> around;
      for (const Box& b : boxes)
        for (int64_t x = index(b.lo[0]) - kReach; x <= index(b.hi[0]) + kReach; ++x)
          for (int64_t y = index(b.lo[1]) - kReach; y <= index(b.hi[1]) + kReach; ++y)
            for (int64_t z = index(b.lo[2]) - kReach; z <= index(b.hi[2]) + kReach; ++z) around.push_back(key(x, y, z));
      std::sort(around.begin(), around.end());
      around.erase(std::unique(around.begin(), around.end()), around.end());
      CellSet reach(around.size());
      for (uint64_t k : around) reach.insert(k);
      near.assign(w.nv(), 0);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, w.nv(), 1 << 15), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t v = r.begin(); v != r.end(); ++v) {
          const double* p = w.pos(static_cast<uint32_t>(v));
          near[v] = reach.contains(key(index(p[0]), index(p[1]), index(p[2])));
        }
      });
    }
    auto overlaps = [](const Box& a, const Box& b) {
      for (int c = 0; c < 3; ++c)
        if (a.hi[c] < b.lo[c] || b.hi[c] < a.lo[c]) return false;
      return true;
    };
    // Every face against the grid: read-only lookups, each face writes its own flag.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, w.nf(), 16384), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t f = r.begin(); f != r.end(); ++f) {
        if (!w.alive[f] || take[f]) continue;
        if (by_vertex && !(near[w.T[3 * f]] && near[w.T[3 * f + 1]] && near[w.T[3 * f + 2]])) continue;
        const Box b = box_of(f);
        const double span = std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
        if (span > 8 * cell) {  // a face much larger than the patches: check it rather than walk cells
          take[f] = 1;
          continue;
        }
        const int64_t x0 = index(b.lo[0]), x1 = index(b.hi[0]), y0 = index(b.lo[1]), y1 = index(b.hi[1]),
                      z0 = index(b.lo[2]), z1 = index(b.hi[2]);
        for (int64_t x = x0; x <= x1 && !take[f]; ++x)
          for (int64_t y = y0; y <= y1 && !take[f]; ++y)
            for (int64_t z = z0; z <= z1 && !take[f]; ++z) {
              const uint64_t k = key(x, y, z);
              if (!is_occupied(k)) continue;
              for (auto it = std::lower_bound(cells.begin(), cells.end(), CellBox{k, 0});
                   it != cells.end() && it->cell == k; ++it)
                if (overlaps(b, boxes[it->box])) {
                  take[f] = 1;
                  break;
                }
            }
      }
    });
  }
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
  const auto& e = em.entries();
  std::vector<std::pair<uint32_t, uint32_t>> g;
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
  if (g.empty()) return 0;

  std::vector<uint8_t> used(g.size(), 0);
  auto next_out = [&](uint32_t v) -> std::size_t {
    auto it = std::lower_bound(g.begin(), g.end(), std::make_pair(v, 0u));
    for (; it != g.end() && it->first == v; ++it)
      if (!used[it - g.begin()]) return static_cast<std::size_t>(it - g.begin());
    return g.size();
  };
  auto opposite_of = [&](uint32_t a, uint32_t b) {
    auto [lo, hi] = em.find(a, b);
    for (std::size_t x = lo; x < hi; ++x)
      if (w.T[e[x].he] == b) return w.T[prev_corner(e[x].he)];
    return kNoVertex;
  };
  VertexFaces vf;
  vf.build(w, &in_scope);
  auto patch = [&](const std::vector<uint32_t>& cycle) {
    if (cycle.size() < 3) return false;
    HoleLoop loop;
    loop.vertices = cycle;
    for (std::size_t i = 0; i < cycle.size(); ++i)
      loop.opposite.push_back(opposite_of(cycle[i], cycle[(i + 1) % cycle.size()]));
    // Existing edges between loop vertices (e.g. a native edge next to the hole): a patch chord
    // there would close a native boundary edge or make an edge non-manifold.
    std::vector<std::pair<uint32_t, uint32_t>> mesh_edges;
    std::unordered_set<uint32_t> on_loop(cycle.begin(), cycle.end());
    for (uint32_t v : on_loop)
      for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x) {
        const uint32_t* t = &w.T[3 * std::size_t(vf.faces[x])];
        for (int k = 0; k < 3; ++k)
          if (t[k] > v && on_loop.count(t[k])) mesh_edges.push_back({v, t[k]});
      }
    auto tris = triangulate_hole(w.P.data(), loop, opt.fill, &mesh_edges);
    if (tris.empty()) return false;
    if (opt.refine) {
      // Scale of a loop vertex: the mean length of its edges in the surrounding mesh.
      std::vector<double> scale(cycle.size(), 0.0);
      double color[4] = {0, 0, 0, 0}, quality = 0;
      for (std::size_t i = 0; i < cycle.size(); ++i) {
        const uint32_t v = cycle[i];
        double sum = 0;
        int n = 0;
        for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x) {
          const uint32_t* t = &w.T[3 * std::size_t(vf.faces[x])];
          for (int k = 0; k < 3; ++k) {
            if (t[k] == v) continue;
            const double *a = w.pos(v), *b = w.pos(t[k]);
            sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            ++n;
          }
        }
        scale[i] = n ? sum / n : 0.0;  // 0: refine_patch uses the mean of the others
        if (!w.C.empty())
          for (int c = 0; c < 4; ++c) color[c] += w.C[4 * std::size_t(v) + c];
        if (!w.Q.empty()) quality += w.Q[v];
      }
      // A region of n outline edges at the surrounding scale needs about n^2 / 11 vertices inside
      // (a disk); more means the outline is far coarser than the scale around it, e.g. a removed
      // spike whose far corner is on the outline. Refining that to the scale would make a patch
      // of up to max_new_vertices the size of the spike, which meets the surface the spike met,
      // again and larger each iteration (seen: 20x20 grid, one vertex moved 1e3 away: 11K new
      // vertices, then 156K intersecting pairs and 1 GB by the third iteration).
      PatchRefineOptions refine_options = opt.refine_options;
      const uint64_t n = cycle.size();
      refine_options.max_new_vertices =
          static_cast<uint32_t>(std::min<uint64_t>(refine_options.max_new_vertices, std::max<uint64_t>(64, n * n)));
      const RefinedPatch rp =
          refine_patch(w.P.data(), static_cast<uint32_t>(w.nv()), cycle, scale, tris, refine_options);
      uint8_t rgba[4];
      for (int c = 0; c < 4; ++c) rgba[c] = static_cast<uint8_t>(std::lround(color[c] / double(cycle.size())));
      std::vector<uint8_t> attributes;  // the loop's blend (blend_items), as colour and quality
      if (w.input_attributes) {
        std::vector<const uint8_t*> from;
        for (uint32_t v : cycle) from.push_back(w.attributes_of(v));
        attributes.resize(w.made.stride);
        blend_items(w.made, from.data(), from.size(), attributes.data());
      }
      for (std::size_t k = 0; k < rp.new_positions.size() / 3; ++k) {
        w.add_vertex(&rp.new_positions[3 * k], rgba, static_cast<float>(quality / double(cycle.size())),
                     attributes.empty() ? nullptr : attributes.data());
        ++ci.vertices_added;
      }
      tris = rp.triangles;
    }
    for (const auto& t : tris) {
      w.add_face(t[0], t[1], t[2], true);
      ++ci.faces_added;
    }
    ++ci.holes_filled;
    return true;
  };

  std::vector<std::vector<uint32_t>> cycles, open_chains;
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
  // An open chain left over ends at a vertex with no way on. Where it ends at one of several
  // coincident copies of a vertex (a split made them) and another chain starts at another copy,
  // the outline passes that point once through each fan: the chains are joined there, at the
  // lowest id, and the next iteration welds the copies back once the patch makes their umbrella
  // one fan (reweld_coincident). (bun_zipper_res3.ply: a 22-edge created hole ran through two
  // such points and stayed open.) Any other open chain is not a hole outline: the faces around
  // that hole disagree on orientation (seen on crude decimations with folds), so no patch can be
  // oriented consistently with all of them. It stays open and the verification reports it.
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
  for (const auto& c : open_chains)
    for (uint32_t v : c) left_open.mark(v);

  // A cycle made only of removed native edges is the rim of a native hole that the removed
  // region surrounded completely: that region is a ring, not a disk. It is joined to the nearest
  // other cycle by a bridge (the polygon runs outer ... a, rim ..., a, outer ...), so one patch
  // fills the ring and the native rim comes back as boundary edges.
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
  for (const auto& c : cycles)
    if (!c.empty() && !patch(c))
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

void run_clean_loop(Work& w, const CleanOptions& opt, CleanLog& log, EdgeMap* alive_edges) {
  std::size_t fresh_from = 0;  // faces from here on were added by the last fill (0: check all)
  // The first iteration checks the whole mesh; each later one only where the previous one
  // removed, added or left open (Scope): vertex positions never change, so a face nothing touched
  // cannot have become degenerate, duplicate or non-manifold.
  Scope scope;
  for (uint32_t iter = 1; iter <= opt.max_iterations; ++iter) {
    const auto t0 = std::chrono::steady_clock::now();
    CleanIteration ci;
    ci.index = iter;
    // The last fill's patches, searched first: when they meet the surface in more pairs than
    // the defects they replaced, the loop is not converging (a patch over a removed spike lies
    // where the spike lay, and refilling what it meets only grows it). That fill is undone, its
    // holes stay open (the verification reports them) and the loop stops. Otherwise these pairs
    // are the iteration's (re-decided at its intersection step; nothing in between adds a face).
    std::vector<std::pair<uint32_t, uint32_t>> patch_pairs;
    const bool patches_searched = iter > 1 && fresh_from < w.nf();
    if (patches_searched) {
      std::vector<uint8_t> fresh(w.nf(), 0);
      std::fill(fresh.begin() + fresh_from, fresh.end(), 1);
      patch_pairs = intersecting_pairs(w, fresh);
      const CleanIteration& last = log.iterations.back();
      if (patch_pairs.size() > last.intersecting_pairs) {
        for (std::size_t f = fresh_from; f < w.nf(); ++f)
          if (w.alive[f]) w.kill(f), ++ci.faces_undone;
        ci.intersecting_pairs = patch_pairs.size();
        log.created_holes_filled -= last.holes_filled;
        log.filled_faces -= last.faces_added;
        log.filled_vertices -= last.vertices_added;
        ci.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        log.iterations.push_back(ci);
        break;
      }
    }
    keep_largest_component(w, &log.removed_components);

    // a. degenerate faces: removed with their vertex ring, so the hole's outline is not degenerate.
    std::vector<uint32_t> ring_seeds, edge_seeds, plain;
    for (std::size_t f = scope.all ? 0 : fresh_from; f < w.nf(); ++f)
      if (w.alive[f] && is_degenerate(w, f)) ring_seeds.push_back(static_cast<uint32_t>(f));
    ci.degenerate_faces = ring_seeds.size();

    // Copies at one point that the last fills joined into one umbrella become one vertex again.
    const bool rewelded = reweld_coincident(w, scope);
    // Topology: duplicates, non-manifold edges and vertices. Over the whole mesh one edge map
    // serves every step of the iteration: from here on it only removes faces until the fill.
    EdgeMap whole;
    if (scope.all) {
      if (iter == 1 && alive_edges && !rewelded) {
        whole = std::move(*alive_edges);
        whole.drop_dead(w.alive);
      } else {
        whole.build(w.T, &w.alive);
      }
      plain = duplicate_faces(w, whole, scope);
    } else {
      const std::vector<uint8_t> in_scope = scope.faces(w);
      EdgeMap em;
      em.build(w.T, &in_scope);
      plain = duplicate_faces(w, em, scope);
    }
    std::vector<uint32_t> nm_dropped;
    resolve_nonmanifold_edges(w, &nm_dropped, scope.all ? nullptr : &scope, scope.all ? &whole : nullptr);
    auto nmv = nonmanifold_vertex_faces(w, scope);
    ci.topology_defects = plain.size() + nm_dropped.size() + nmv.size();
    plain.insert(plain.end(), nmv.begin(), nmv.end());

    // b. self-intersections: both faces, with their edge neighbours the first time and their
    // vertex ring later, so a patch that keeps meeting the surface gets more room.
    std::vector<std::pair<uint32_t, uint32_t>> pairs;
    if (iter == 1 && w.await_input_pairs) w.await_input_pairs();
    if (iter == 1 && w.have_input_pairs) {
      // The input's search stands for untouched faces: welding only adds shared vertices (which
      // can only turn an improper pair proper), so re-decide the input's pairs and search again
      // only around faces re-pointed by splits and snapping.
      for (auto [a, b] : w.input_pairs)
        if (w.alive[a] && w.alive[b] && faces_intersect_improperly(w.P.data(), &w.T[3 * std::size_t(a)], &w.T[3 * std::size_t(b)]))
          pairs.push_back({a, b});
      std::vector<uint8_t> touched = w.touched;
      if (std::find(touched.begin(), touched.end(), 1) != touched.end())
        for (auto pr : intersecting_pairs(w, touched)) pairs.push_back(pr);
      std::sort(pairs.begin(), pairs.end());
      pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    } else {
      if (patches_searched) {
        // Faces may have gone and copies been welded since (which only makes pairs proper).
        for (auto [a, b] : patch_pairs)
          if (w.alive[a] && w.alive[b] && faces_intersect_improperly(w.P.data(), &w.T[3 * std::size_t(a)], &w.T[3 * std::size_t(b)]))
            pairs.push_back({a, b});
      } else if (iter == 1) {
        pairs = intersecting_pairs(w, {});
      }  // else nothing new since the last search
    }
    ci.intersecting_pairs = pairs.size();
    // Faces around each vertex, for the rings and the blocked test: only when something was found
    // (the last iteration never finds anything, and this is a pass over every face).
    VertexFaces vf;
    if (!pairs.empty() || !ring_seeds.empty() || !plain.empty()) vf.build(w);
    if (w.defer_blocked && !w.frozen.empty()) {
      // In a cluster, a defect whose removal would reach a frozen face (the cluster's border) cannot
      // be removed whole here: a patch refilled against what it could not change meets it again.
      // It goes to the border band as it is, with two more vertex rings so the band has room to
      // remove all of it (a spike's fan, say). Same for a degenerate face there.
      auto blocked = [&](uint32_t f) {
        if (w.is_frozen(f)) return true;
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = w.T[3 * std::size_t(f) + k];
          for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x)
            if (w.is_frozen(vf.faces[x])) return true;
        }
        return false;
      };
      std::vector<uint32_t> seeds;
      std::vector<std::pair<uint32_t, uint32_t>> free_pairs;
      for (auto [a, b] : pairs)
        if (blocked(a) || blocked(b)) seeds.push_back(a), seeds.push_back(b);
        else free_pairs.push_back({a, b});
      pairs.swap(free_pairs);
      std::vector<uint32_t> free_degenerate, free_plain;
      for (uint32_t f : ring_seeds) (blocked(f) ? seeds : free_degenerate).push_back(f);
      ring_seeds.swap(free_degenerate);
      for (uint32_t f : plain) (blocked(f) ? seeds : free_plain).push_back(f);
      plain.swap(free_plain);
      defer_with_rings(w, std::move(seeds));
    }
    for (auto [a, b] : pairs) {
      (iter == 1 ? edge_seeds : ring_seeds).push_back(a);
      (iter == 1 ? edge_seeds : ring_seeds).push_back(b);
    }

    // A frozen seed cannot go, so removing its neighbours would only be refilled next time:
    // such defects are left to the pass that owns the face (the border band).
    if (!w.frozen.empty()) {
      auto drop_frozen = [&](std::vector<uint32_t>& v) {
        v.erase(std::remove_if(v.begin(), v.end(), [&](uint32_t f) { return w.is_frozen(f); }), v.end());
      };
      drop_frozen(plain);
      drop_frozen(ring_seeds);
      drop_frozen(edge_seeds);
    }
    std::vector<uint8_t> remove(w.nf(), 0);
    for (uint32_t f : plain) remove[f] = 1;
    for (uint32_t f : ring_seeds) {
      remove[f] = 1;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = w.T[3 * f + k];
        for (uint32_t x = vf.offset[v]; x < vf.offset[v + 1]; ++x) remove[vf.faces[x]] = 1;
      }
    }
    if (!edge_seeds.empty()) {
      EdgeMap built;  // (the whole map may still list faces dropped since: they are not alive)
      if (!scope.all) built.build(w.T, &w.alive);
      const EdgeMap& em = scope.all ? whole : built;
      for (uint32_t f : edge_seeds) {
        remove[f] = 1;
        for (int k = 0; k < 3; ++k) {
          auto [lo, hi] = em.find(w.T[3 * f + k], w.T[3 * f + (k + 1) % 3]);
          for (std::size_t x = lo; x < hi; ++x) remove[em.entries()[x].he / 3] = 1;
        }
      }
    }
    Scope next = opt.local_rechecks ? Scope::none() : Scope();
    for (uint32_t f : nm_dropped) next.mark_face(w, f);
    for (std::size_t f = 0; f < w.nf(); ++f)
      if (remove[f] && w.alive[f] && !w.is_frozen(f)) {
        w.kill(f);
        ++ci.faces_removed;
        next.mark_face(w, f);
      }
    ci.faces_removed += nm_dropped.size();

    // c. fill what cleaning opened (also holes opened by earlier stages' removals): at this
    // iteration's scope and the faces it removed.
    fresh_from = w.nf();
    Scope fill_scope = scope;
    if (!fill_scope.all)
      for (std::size_t v = 0; v < next.vertex.size(); ++v)
        if (next.vertex[v]) fill_scope.mark(static_cast<uint32_t>(v));
    fill_created_holes(w, opt, ci, fill_scope, next, scope.all ? &whole : nullptr);
    for (std::size_t f = fresh_from; f < w.nf(); ++f) next.mark_face(w, f);
    scope = std::move(next);
    ci.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    log.iterations.push_back(ci);
    log.created_holes_filled += ci.holes_filled;
    log.filled_faces += ci.faces_added;
    log.filled_vertices += ci.vertices_added;
    // Defects only frozen faces could resolve are found again and again: an iteration that
    // changed nothing ends the loop (without frozen faces every defect found removes a face).
    if (ci.faces_removed == 0 && ci.holes_filled == 0) break;
  }
  keep_largest_component(w, &log.removed_components);
}

}  // namespace gravifix::clean_detail
