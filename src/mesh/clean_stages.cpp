// Stages 1-4 of the cleaning pipeline: load and weld, topology, components, native boundaries.
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "clean_work.hpp"
#include "parallel_bucket.hpp"
#include "union_find.hpp"
#include "vec3.hpp"

namespace gravifix::clean_detail {

namespace {

double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Groups (of two or more, ascending ids) of the given vertices that have identical coordinates,
// compared by value so -0.0 and +0.0 are the same coordinate; the groups in coordinate order.
// Vertices are bucketed by a hash of their coordinates (a parallel counting sort, ids stay in
// the given order inside a bucket), and only buckets of two or more are looked into: a sort of all
// ids by coordinates was a third of stage 1.
std::vector<std::vector<uint32_t>> group_by_position(const double* P, const std::vector<uint32_t>& ids) {
  auto at = [P](uint32_t v) { return P + 3 * std::size_t(v); };
  auto same = [&](uint32_t a, uint32_t b) {
    const double *p = at(a), *q = at(b);
    return p[0] == q[0] && p[1] == q[1] && p[2] == q[2];
  };
  std::size_t buckets = 1;
  while (buckets < ids.size()) buckets <<= 1;
  const uint64_t mask = buckets - 1;
  auto bucket_of = [&](uint32_t v) {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (int c = 0; c < 3; ++c) {
      const double x = at(v)[c] + 0.0;  // -0.0 + 0.0 is +0.0: equal values hash alike
      h = (h ^ std::bit_cast<uint64_t>(x)) * 0xff51afd7ed558ccdull;
      h ^= h >> 32;
    }
    return h & mask;
  };
  std::vector<uint32_t> bucketed;
  const std::vector<uint32_t> start = parallel_bucket<uint32_t>(
      ids.size(), buckets, bucketed, [&](std::size_t i, auto&& emit) { emit(bucket_of(ids[i]), ids[i]); });
  tbb::enumerable_thread_specific<std::vector<std::vector<uint32_t>>> found;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, buckets, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    auto& out = found.local();
    std::vector<uint32_t> rest;
    for (std::size_t b = r.begin(); b != r.end(); ++b) {
      if (start[b + 1] - start[b] < 2) continue;
      rest.assign(bucketed.begin() + start[b], bucketed.begin() + start[b + 1]);
      while (rest.size() > 1) {  // a bucket holds one or two positions almost always
        std::vector<uint32_t> group, other;
        for (uint32_t v : rest) (same(v, rest[0]) ? group : other).push_back(v);
        if (group.size() > 1) {
          std::sort(group.begin(), group.end());
          out.push_back(std::move(group));
        }
        rest.swap(other);
      }
    }
  });
  std::vector<std::vector<uint32_t>> groups;
  for (auto& part : found)
    for (auto& g : part) groups.push_back(std::move(g));
  auto less = [&](const std::vector<uint32_t>& ga, const std::vector<uint32_t>& gb) {
    const double *p = at(ga[0]), *q = at(gb[0]);
    if (p[0] != q[0]) return p[0] < q[0];
    if (p[1] != q[1]) return p[1] < q[1];
    return p[2] < q[2];
  };
  std::sort(groups.begin(), groups.end(), less);
  return groups;
}

double face_area(const Work& w, std::size_t f) {
  const Vec3 a = vec3_at(w.pos(w.T[3 * f]), 0);
  return 0.5 * norm(cross(vec3_at(w.pos(w.T[3 * f + 1]), 0) - a, vec3_at(w.pos(w.T[3 * f + 2]), 0) - a));
}

// Drops faces with a repeated index and all but the first of faces with the same vertex set.
// Duplicates share their smallest vertex, so faces are bucketed by it (in face order) and only
// compared inside a bucket: parallel, and a global sort of the face keys was half of stage 1.
void drop_repeated_and_duplicates(Work& w, CleanLog& log) {
  for (std::size_t f = 0; f < w.nf(); ++f)
    if (w.alive[f] && has_repeated_index(&w.T[3 * f])) {
      w.kill(f);
      ++log.repeated_index_faces_dropped;
    }
  auto sorted_key = [&](uint32_t f) {
    std::array<uint32_t, 3> k = {w.T[3 * std::size_t(f)], w.T[3 * std::size_t(f) + 1], w.T[3 * std::size_t(f) + 2]};
    std::sort(k.begin(), k.end());
    return k;
  };
  std::vector<uint32_t> by_min;
  const std::vector<uint32_t> start = parallel_bucket<uint32_t>(w.nf(), w.nv(), by_min, [&](std::size_t f, auto&& emit) {
    if (!w.alive[f]) return;
    const uint32_t* t = &w.T[3 * f];
    emit(std::min({t[0], t[1], t[2]}), static_cast<uint32_t>(f));
  });
  // Faces are killed inside their own bucket only, so buckets can be handled in parallel.
  const uint64_t dropped = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, w.nv(), 1 << 14), uint64_t(0),
      [&](const tbb::blocked_range<std::size_t>& r, uint64_t n) {
        std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> keys;
        for (std::size_t v = r.begin(); v != r.end(); ++v) {
          const uint32_t b = start[v], e = start[v + 1];
          if (e - b < 2) continue;
          keys.clear();
          for (uint32_t i = b; i < e; ++i) keys.push_back({sorted_key(by_min[i]), by_min[i]});
          std::sort(keys.begin(), keys.end());
          for (std::size_t i = 1; i < keys.size(); ++i)
            if (keys[i].first == keys[i - 1].first) {
              w.kill(keys[i].second);
              ++n;
            }
        }
        return n;
      },
      [](uint64_t a, uint64_t b) { return a + b; });
  log.duplicate_faces_dropped += dropped;
}

// Splits every vertex whose faces form several edge-connected fans: the fan with the most corners
// keeps the vertex, each other fan gets a copy (same position and colour).
uint64_t split_nonmanifold_vertices(Work& w) {
  const std::vector<FanCorner> cs = nonmanifold_fans(w);
  uint64_t copies = 0;
  // In a cluster a vertex with a frozen face keeps its fans: the defect goes to the band whole,
  // where a copy made here would be a new vertex the clusters' native edges could not name.
  std::vector<uint8_t> frozen_at;
  if (w.defer_blocked && !w.frozen.empty()) {
    frozen_at.assign(w.nv(), 0);
    for (const FanCorner& fc : cs)
      if (w.is_frozen(fc.c / 3)) frozen_at[fc.v] = 1;
  }
  for (const FanRange& fan : minor_fans(cs, &w)) {
    if (!frozen_at.empty() && frozen_at[fan.vertex]) continue;
    const uint32_t copy = w.copy_vertex(fan.vertex);
    ++copies;
    for (std::size_t a = fan.begin; a < fan.end; ++a) {
      w.T[cs[a].c] = copy;
      w.touch(cs[a].c / 3);
    }
  }
  return copies;
}

// Makes orientation consistent across every manifold edge, shell by shell, flipping the minority
// so that most faces keep their winding. A face that would close a non-orientable loop is dropped
// (this cuts the seam; the hole it leaves is native by the pipeline's order, see docs/clean.md).
void orient_shells(Work& w, CleanLog& log, const EdgeMap* alive_edges) {
  const std::size_t nf = w.nf();
  EdgeMap built;
  if (!alive_edges) built.build(w.T, &w.alive);
  const EdgeMap& em = alive_edges ? *alive_edges : built;
  // Already consistent across every manifold edge (most scans): nothing flips and, since a
  // non-orientable piece cannot be consistent everywhere, no seam needs cutting. The walk over
  // the shells below is serial and cost a tenth of the whole clean at 4M faces.
  {
    const auto& e = em.entries();
    const std::size_t n = e.size();
    const bool inconsistent = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, 1 << 16), false,
        [&](const tbb::blocked_range<std::size_t>& r, bool found) {
          for (std::size_t k = r.begin(); k != r.end() && !found; ++k)
            found = k + 1 < n && e[k].key == e[k + 1].key && (k == 0 || e[k - 1].key != e[k].key) &&
                    (k + 2 >= n || e[k + 2].key != e[k].key) && w.T[e[k].he] == w.T[e[k + 1].he];
          return found;
        },
        [](bool a, bool b) { return a || b; });
    if (!inconsistent) return;
  }
  std::vector<uint32_t> twin(3 * nf, kNoVertex);
  {
    // An edge of exactly two faces is the run starting at its first entry: one writer per edge.
    const auto& e = em.entries();
    const std::size_t n = e.size();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k)
        if (k + 1 < n && e[k].key == e[k + 1].key && (k == 0 || e[k - 1].key != e[k].key) &&
            (k + 2 >= n || e[k + 2].key != e[k].key)) {
          twin[e[k].he] = e[k + 1].he;
          twin[e[k + 1].he] = e[k].he;
        }
    });
  }
  std::vector<int8_t> flip(nf, -1);  // -1 unvisited, 0 keep, 1 flip
  std::vector<uint32_t> stack, shell;
  for (std::size_t seed = 0; seed < nf; ++seed) {
    if (!w.alive[seed] || flip[seed] >= 0 || has_repeated_index(&w.T[3 * seed])) continue;
    flip[seed] = 0;
    stack.assign(1, static_cast<uint32_t>(seed));
    shell.clear();
    while (!stack.empty()) {
      const uint32_t f = stack.back();
      stack.pop_back();
      if (!w.alive[f]) continue;
      shell.push_back(f);
      for (uint32_t k = 0; k < 3; ++k) {
        const uint32_t h = 3 * f + k, h2 = twin[h];
        if (h2 == kNoVertex) continue;
        const uint32_t g = h2 / 3;
        if (!w.alive[g]) continue;
        const bool consistent = w.T[h] != w.T[h2];
        const int8_t want = static_cast<int8_t>(flip[f] ^ (consistent ? 0 : 1));
        if (flip[g] < 0) {
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want && !w.is_frozen(g)) {
          w.kill(g);
          ++log.nonorientable_faces_dropped;
        }
      }
    }
    // Frozen faces (a cluster's border) fix the orientation of their shell: the rest follows them.
    std::size_t flips = 0, frozen_flips = 0, frozen_count = 0;
    for (uint32_t f : shell) {
      flips += flip[f] == 1;
      if (w.is_frozen(f)) ++frozen_count, frozen_flips += flip[f] == 1;
    }
    const bool invert = frozen_count ? 2 * frozen_flips > frozen_count : 2 * flips > shell.size();
    for (uint32_t f : shell) {
      if (!w.alive[f] || w.is_frozen(f)) continue;
      if ((flip[f] == 1) != invert) {
        std::swap(w.T[3 * f + 1], w.T[3 * f + 2]);
        ++log.faces_flipped;
      }
    }
  }
}

double median_edge_length(const Work& w) {
  std::vector<double> len;
  const std::size_t nf = w.nf();
  const std::size_t stride = std::max<std::size_t>(1, nf / 200000);  // a sample is enough for a median
  for (std::size_t f = 0; f < nf; f += stride) {
    if (!w.alive[f]) continue;
    const double *a = w.pos(w.T[3 * f]), *b = w.pos(w.T[3 * f + 1]);
    const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    len.push_back(std::sqrt(dot3(d, d)));
  }
  if (len.empty()) return 0;
  std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
  return len[len.size() / 2];
}

struct Components {
  std::vector<uint32_t> of_face;  // component root per face (kNoVertex for dead faces)
  std::unordered_map<uint32_t, double> area;
  std::unordered_map<uint32_t, uint64_t> faces;
  uint32_t largest = kNoVertex;
};

Components find_components(const Work& w) {
  UnionFind uf(w.nv());
  for (std::size_t f = 0; f < w.nf(); ++f)
    if (w.alive[f]) {
      uf.unite(w.T[3 * f], w.T[3 * f + 1]);
      uf.unite(w.T[3 * f], w.T[3 * f + 2]);
    }
  // Per-root sums in arrays, then maps of the (few) roots: a map update per face was most of the
  // cost. The areas are summed in face order, as before.
  std::vector<double> area(w.nv(), 0.0);
  std::vector<uint64_t> faces(w.nv(), 0);
  Components c;
  c.of_face.assign(w.nf(), kNoVertex);
  for (std::size_t f = 0; f < w.nf(); ++f) {
    if (!w.alive[f]) continue;
    const uint32_t r = uf.find(w.T[3 * f]);
    c.of_face[f] = r;
    area[r] += face_area(w, f);
    ++faces[r];
  }
  for (uint32_t r = 0; r < w.nv(); ++r) {
    if (!faces[r]) continue;
    c.area[r] = area[r];
    c.faces[r] = faces[r];
    if (c.largest == kNoVertex || area[r] > area[c.largest]) c.largest = r;  // ties: the lower root
  }
  return c;
}

// Joins components whose boundary comes within `tol` of the largest component's boundary, by
// snapping their boundary vertices onto the nearest boundary vertex of the largest. Returns the
// number of vertices snapped.
uint64_t join_close_components(Work& w, double tol, CleanLog& log) {
  if (tol <= 0) return 0;
  Components comp = find_components(w);
  if (comp.area.size() < 2) return 0;
  EdgeMap em;
  em.build(w.T, &w.alive);
  std::vector<uint8_t> main_boundary(w.nv(), 0), other_boundary(w.nv(), 0);
  std::vector<uint32_t> comp_of_vertex(w.nv(), kNoVertex);
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i != 1) return;
    const uint32_t h = em.entries()[i].he, f = h / 3;
    for (uint32_t v : {w.T[h], w.T[next_corner(h)]}) {
      if (comp.of_face[f] == comp.largest) main_boundary[v] = 1;
      else other_boundary[v] = 1, comp_of_vertex[v] = comp.of_face[f];
    }
  });
  // Grid hash over the largest component's boundary vertices, cell = tol.
  auto cell = [tol](const double* p, int dx, int dy, int dz) {
    const int64_t x = static_cast<int64_t>(std::floor(p[0] / tol)) + dx;
    const int64_t y = static_cast<int64_t>(std::floor(p[1] / tol)) + dy;
    const int64_t z = static_cast<int64_t>(std::floor(p[2] / tol)) + dz;
    return (uint64_t(x) * 73856093u) ^ (uint64_t(y) * 19349663u) ^ (uint64_t(z) * 83492791u);
  };
  std::unordered_multimap<uint64_t, uint32_t> grid;
  for (uint32_t v = 0; v < w.nv(); ++v)
    if (main_boundary[v]) grid.emplace(cell(w.pos(v), 0, 0, 0), v);
  std::vector<uint32_t> target(w.nv(), kNoVertex);
  for (uint32_t v = 0; v < w.nv(); ++v) {
    if (!other_boundary[v]) continue;
    double best = tol * tol;
    uint32_t best_v = kNoVertex;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto [a, b] = grid.equal_range(cell(w.pos(v), dx, dy, dz));
          for (auto it = a; it != b; ++it) {
            const double* q = w.pos(it->second);
            const double* p = w.pos(v);
            const double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
            const double d2 = dot3(d, d);
            if (d2 <= best && (best_v == kNoVertex || d2 < best || it->second < best_v)) best = d2, best_v = it->second;
          }
        }
    target[v] = best_v;
  }
  // A seam is made of edges: a boundary edge of the other component whose two ends land on the
  // two ends of a boundary edge of the largest. Only the ends of such edges are snapped; a vertex
  // that lands near the largest's boundary without its edge doing so would make a pinch, and the
  // faces around it would be stretched onto the other piece (seen: two grids of 1 and 0.5
  // spacing 0.1 apart, every other vertex snapped, the seam never closed, the kept piece's
  // outline a zig-zag).
  std::vector<uint8_t> on_seam(w.nv(), 0);
  std::unordered_map<uint32_t, uint64_t> seam_edges;  // per component root
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i != 1) return;
    const uint32_t h = em.entries()[i].he, a = w.T[h], b = w.T[next_corner(h)];
    if (!other_boundary[a] || !other_boundary[b] || target[a] == kNoVertex || target[b] == kNoVertex ||
        target[a] == target[b])
      return;
    auto [lo, hi] = em.find(target[a], target[b]);
    if (hi - lo != 1 || comp.of_face[em.entries()[lo].he / 3] != comp.largest) return;
    on_seam[a] = on_seam[b] = 1;
    ++seam_edges[comp.of_face[h / 3]];
  });
  // A component touching along one edge is not a seam either: joining it would make a hinge.
  constexpr uint64_t kMinSeamEdges = 2;
  auto joins = [&](uint32_t v) {
    if (!on_seam[v]) return false;
    auto it = seam_edges.find(comp_of_vertex[v]);
    return it != seam_edges.end() && it->second >= kMinSeamEdges;
  };
  for (auto& [r, n] : seam_edges)
    if (n >= kMinSeamEdges) ++log.components_joined;
  for (std::size_t f = 0; f < w.nf(); ++f) {
    if (!w.alive[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = w.T[3 * f + k];
      if (joins(v)) w.T[3 * f + k] = target[v], w.touch(f);
    }
  }
  uint64_t snapped = 0;
  std::unordered_map<uint32_t, uint32_t> renamed;  // base id of a snapped vertex -> its target's
  for (uint32_t v = 0; v < w.nv(); ++v)
    if (joins(v)) {
      ++snapped;
      renamed.emplace(w.base[v], w.base[target[v]]);
    }
  // The input's boundary edges at snapped vertices now end at their targets: the outline moved
  // by the snap is still the native outline (the seam's own edges become interior).
  std::vector<uint64_t> moved;
  for (uint64_t k : w.input_boundary) {
    const auto a = renamed.find(uint32_t(k >> 32)), b = renamed.find(uint32_t(k));
    if (a == renamed.end() && b == renamed.end()) continue;
    moved.push_back(edge_key(a != renamed.end() ? a->second : uint32_t(k >> 32), b != renamed.end() ? b->second : uint32_t(k)));
  }
  w.input_boundary.insert(moved.begin(), moved.end());
  return snapped;
}

}  // namespace

std::vector<uint8_t> Scope::faces(const Work& w) const {
  if (all) return w.alive;
  std::vector<uint8_t> in(w.nf(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, w.nf(), 1 << 15), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f != r.end(); ++f)
      in[f] = w.alive[f] && (has(w.T[3 * f]) || has(w.T[3 * f + 1]) || has(w.T[3 * f + 2]));
  });
  return in;
}

std::vector<FanCorner> nonmanifold_fans(const Work& w, const Scope* scope) {
  return vertex_fans(
      w.T.data(), w.nf(), w.nv(), [&](std::size_t f) { return w.alive[f] && !has_repeated_index(&w.T[3 * f]); },
      [&](uint32_t v) { return !scope || scope->has(v); });
}

std::vector<FanRange> minor_fans(const std::vector<FanCorner>& cs, const Work* frozen_of) {
  std::vector<FanRange> out;
  std::vector<FanRange> fans;
  for (std::size_t i = 0; i < cs.size();) {
    std::size_t j = i;
    while (j < cs.size() && cs[j].v == cs[i].v) ++j;
    fans.clear();  // of vertex cs[i].v: [i, j) grouped by root
    for (std::size_t a = i; a < j;) {
      std::size_t b = a;
      while (b < j && cs[b].root == cs[a].root) ++b;
      fans.push_back({cs[i].v, a, b});
      a = b;
    }
    std::size_t main = 0;
    for (std::size_t k = 1; k < fans.size(); ++k)
      if (fans[k].end - fans[k].begin > fans[main].end - fans[main].begin) main = k;
    // A frozen face is never re-pointed or removed, so the fan holding one is the one that stays.
    // Two such fans: nothing here can separate them (a cluster hands that vertex on whole).
    std::size_t frozen_fans = 0;
    if (frozen_of && !frozen_of->frozen.empty())
      for (std::size_t k = 0; k < fans.size(); ++k)
        for (std::size_t a = fans[k].begin; a < fans[k].end; ++a)
          if (frozen_of->is_frozen(cs[a].c / 3)) {
            if (frozen_fans++ == 0) main = k;
            break;
          }
    if (frozen_fans <= 1)
      for (std::size_t k = 0; k < fans.size(); ++k)
        if (k != main) out.push_back(fans[k]);
    i = j;
  }
  return out;
}

void face_normal(const Work& w, std::size_t f, double n[3]) {
  const Vec3 a = vec3_at(w.pos(w.T[3 * f]), 0);
  const Vec3 x = cross(vec3_at(w.pos(w.T[3 * f + 1]), 0) - a, vec3_at(w.pos(w.T[3 * f + 2]), 0) - a);
  const double l = norm(x);
  n[0] = x.x, n[1] = x.y, n[2] = x.z;
  // Divided by l, not normalized(): that scales by 1 / l, which rounds differently.
  if (l > 0) n[0] /= l, n[1] /= l, n[2] /= l;
}

// Rule: of the faces on a non-manifold edge keep the pair that continues the surface most smoothly
// — consistently oriented pairs first (they can belong to one oriented sheet), then (in stage 2,
// `by_sheets`) pairs whose faces lie on larger sheets (see kSheetCap), then the largest dot product of normals (the
// flattest continuation). Fins and second layers fold away from the sheet, so they lose; ties go
// to the lower face ids for determinism.
//
// A sheet is a set of faces joined across manifold edges. A flap (a few faces hanging by
// non-manifold edges alone) can lie in the surface, over the faces it competes with:
// bun_zipper_res2.ply has such triangles and pairs of triangles, each stored twice with both
// windings. The flap was the flatter and won; its loser left a hole whose outline ran along the
// flap's free edges, which the input had as boundary once the second copy was dropped, so the
// hole counted as half native and stayed open (the scan ended `partial`).
// Sheets are compared by their face count up to this cap: a flap or small fin loses to the
// surface, while among larger sheets (the surface, a second layer) the rule stays the flattest
// continuation, whatever their sizes (a cluster sees only part of a sheet).
constexpr uint32_t kSheetCap = 64;

uint64_t resolve_nonmanifold_edges(Work& w, std::vector<uint32_t>* dropped, const Scope* scope,
                                   const EdgeMap* alive_edges, bool by_sheets) {
  uint64_t n_dropped = 0;
  std::vector<uint32_t> defer_seeds;
  // One pass: every edge with more than two faces keeps two and loses the rest, and removing
  // faces never gives an edge more, so a second pass would only find the edges left to the band
  // again (it rebuilt the whole edge map to find nothing: a tenth of a second at 4M faces).
  {
    EdgeMap built;
    if (!alive_edges) {
      const std::vector<uint8_t> in_scope = scope ? scope->faces(w) : std::vector<uint8_t>();
      built.build(w.T, scope ? &in_scope : &w.alive);
    }
    const EdgeMap& em = alive_edges ? *alive_edges : built;
    std::vector<uint32_t> kill;
    // Sheets, only when some edge is non-manifold: faces joined across edges with two faces.
    std::vector<uint32_t> sheet_of;  // per face: its sheet's face count, capped
    if (by_sheets) {
      bool any = false;
      em.for_each_edge([&](std::size_t i, std::size_t j) { any = any || j - i > 2; });
      if (any) {
        const auto& e = em.entries();
        UnionFind sheets(w.nf());
        em.for_each_edge([&](std::size_t i, std::size_t j) {
          if (j - i == 2) sheets.unite(e[i].he / 3, e[i + 1].he / 3);
        });
        std::vector<uint32_t> count(w.nf(), 0);
        for (uint32_t f = 0; f < w.nf(); ++f) ++count[sheets.find(f)];
        sheet_of.resize(w.nf());
        for (uint32_t f = 0; f < w.nf(); ++f) sheet_of[f] = std::min(kSheetCap, count[sheets.find(f)]);
      }
    }
    auto sheet_size = [&](uint32_t f) { return sheet_of.empty() ? kSheetCap : sheet_of[f]; };
    em.for_each_edge([&](std::size_t i, std::size_t j) {
      if (j - i <= 2) return;
      const auto& e = em.entries();
      if (scope && !scope->has(uint32_t(e[i].key >> 32)) && !scope->has(uint32_t(e[i].key))) return;
      // With frozen faces on the edge: a cluster hands the edge's other faces to the band; the
      // band keeps the frozen ones (at most two) and chooses among the rest.
      std::size_t frozen = 0;
      for (std::size_t a = i; a < j; ++a) frozen += w.is_frozen(e[a].he / 3);
      if (frozen && (w.defer_blocked || frozen > 2)) {
        if (w.defer_blocked)
          for (std::size_t a = i; a < j; ++a)
            if (!w.is_frozen(e[a].he / 3)) defer_seeds.push_back(e[a].he / 3);
        return;
      }
      double best = -1e300;
      std::size_t bi = i, bj = i + 1;
      for (std::size_t a = i; a < j; ++a)
        for (std::size_t b = a + 1; b < j; ++b) {
          const std::size_t kept_frozen = w.is_frozen(e[a].he / 3) + w.is_frozen(e[b].he / 3);
          if (kept_frozen < frozen) continue;  // a frozen face cannot be dropped
          double na[3], nb[3];
          face_normal(w, e[a].he / 3, na);
          face_normal(w, e[b].he / 3, nb);
          const bool consistent = w.T[e[a].he] != w.T[e[b].he];
          // Lexicographic in bands: orientation, then the smaller sheet (10 apart), then the dot.
          const uint32_t sheet = std::min(sheet_size(e[a].he / 3), sheet_size(e[b].he / 3));
          const double score = (consistent ? dot3(na, nb) : -dot3(na, nb) - 1e6) + 10.0 * sheet;
          if (score > best) best = score, bi = a, bj = b;
        }
      for (std::size_t a = i; a < j; ++a)
        if (a != bi && a != bj) kill.push_back(e[a].he / 3);
    });
    std::sort(kill.begin(), kill.end());
    kill.erase(std::remove_if(kill.begin(), kill.end(), [&](uint32_t f) { return w.is_frozen(f); }), kill.end());
    kill.erase(std::unique(kill.begin(), kill.end()), kill.end());
    for (uint32_t f : kill)
      if (w.alive[f]) {
        w.kill(f);
        ++n_dropped;
        if (dropped) dropped->push_back(f);
      }
  }
  defer_with_rings(w, std::move(defer_seeds));
  return n_dropped;
}

void load_and_weld(const IndexedMesh& in, Work& w, CleanLog& log, EdgeMap* edges_out) {
  const std::size_t nv = in.vertex_count();
  w.P = in.positions;
  w.C = in.colors;
  w.Q = in.quality;
  w.origin.resize(nv);
  std::iota(w.origin.begin(), w.origin.end(), 0u);
  w.base = w.origin;
  std::vector<uint8_t> finite(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    finite[v] = std::isfinite(w.P[3 * v]) && std::isfinite(w.P[3 * v + 1]) && std::isfinite(w.P[3 * v + 2]);
    log.invalid_vertices_dropped += !finite[v];
  }
  // Identical coordinates (by value: -0.0 == +0.0) map to the lowest index of their group.
  std::vector<uint32_t> order;
  order.reserve(nv);
  for (std::size_t v = 0; v < nv; ++v)
    if (finite[v]) order.push_back(static_cast<uint32_t>(v));
  std::vector<uint32_t> rep(nv);
  std::iota(rep.begin(), rep.end(), 0u);
  for (const auto& g : group_by_position(w.P.data(), std::move(order)))
    for (std::size_t k = 1; k < g.size(); ++k) {
      rep[g[k]] = g[0];
      ++log.vertices_welded;
    }
  const std::size_t nf = in.face_count();
  w.T.reserve(in.triangles.size());
  std::vector<uint32_t> invalid;
  for (std::size_t f = 0; f < nf; ++f) {
    const uint32_t* t = &in.triangles[3 * f];
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) {
      ++log.invalid_faces_dropped;
      continue;
    }
    if (!finite[t[0]] || !finite[t[1]] || !finite[t[2]]) invalid.push_back(static_cast<uint32_t>(w.nf()));
    w.add_face(rep[t[0]], rep[t[1]], rep[t[2]], false);
  }
  drop_repeated_and_duplicates(w, log);
  // The input's boundary is taken with the faces at NaN vertices still present: the hole their
  // removal opens is cleaning's doing, so it must not count as native (it gets filled).
  EdgeMap em;
  em.build(w.T, &w.alive);
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i == 1) w.input_boundary.insert(uint64_t{em.entries()[i].key});  // a copy: the record is packed
  });
  for (uint32_t f : invalid)
    if (w.alive[f]) {
      w.kill(f);
      ++log.invalid_faces_dropped;
    }
  if (edges_out) *edges_out = std::move(em);
}

// Holes opened by dropping faces at non-manifold edges that run into a native hole (a boundary
// loop with edges of both kinds) cannot be filled: a fill restores only native edges whose face
// the loop removed, and restoring these would rebuild the non-manifold edge. As at a pinch, the
// native hole widens instead: the new edges of such a loop are native, and the dropped faces on
// its rim count as removed to widen it. A loop of new edges only is a created hole, filled in
// stage 5. Without this, bun_zipper_res2.ply kept two notches open (a triangle stored twice with
// both windings on a hole's rim) and ended partial. Returns the edges made native.
uint64_t widen_rims(Work& w, const std::vector<uint32_t>& dropped, const EdgeMap* alive_edges) {
  if (dropped.empty()) return 0;
  EdgeMap built;
  if (!alive_edges) built.build(w.T, &w.alive);
  const EdgeMap& em = alive_edges ? *alive_edges : built;
  UnionFind loops(w.nv());
  std::vector<uint32_t> fresh;  // boundary half-edges that are not the input's
  std::vector<uint8_t> native_loop(w.nv(), 0);
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i != 1) return;
    const uint32_t h = em.entries()[i].he, a = w.T[h], b = w.T[next_corner(h)];
    loops.unite(a, b);
    if (w.input_boundary.count(edge_key(w.base[a], w.base[b])) || w.pinch_exposed.count(directed_key(w.base[a], w.base[b])))
      native_loop[a] = 1;
    else
      fresh.push_back(h);
  });
  for (uint32_t v = 0; v < w.nv(); ++v)
    if (native_loop[v]) native_loop[loops.find(v)] = 1;
  uint64_t made = 0;
  for (uint32_t h : fresh) {
    const uint32_t a = w.T[h], b = w.T[next_corner(h)];
    if (!native_loop[loops.find(a)]) continue;
    w.pinch_exposed.insert(directed_key(w.base[a], w.base[b]));
    ++made;
  }
  if (made)
    for (uint32_t f : dropped)
      for (int k = 0; k < 3; ++k)
        if (w.input_boundary.count(edge_key(w.base[w.T[3 * f + k]], w.base[w.T[3 * f + (k + 1) % 3]]))) {
          w.pinch_removed.push_back(f);
          break;
        }
  return made;
}

void repair_topology(Work& w, CleanLog& log, EdgeMap* alive_edges) {
  // The map holds while faces are only removed (dead entries dropped); a split re-points faces.
  if (alive_edges) alive_edges->drop_dead(w.alive);
  std::vector<uint32_t> dropped;
  log.nonmanifold_edge_faces_dropped += resolve_nonmanifold_edges(w, &dropped, nullptr, alive_edges, true);
  const uint64_t copies = split_nonmanifold_vertices(w);
  log.nonmanifold_vertices_split += copies;
  if (alive_edges && copies == 0) alive_edges->drop_dead(w.alive);
  log.rim_edges_made_native += widen_rims(w, dropped, copies == 0 ? alive_edges : nullptr);
  orient_shells(w, log, copies == 0 ? alive_edges : nullptr);
}

void keep_largest_component(Work& w, std::vector<RemovedComponent>* removed) {
  if (w.keep_all) return;
  Components comp = find_components(w);
  if (comp.area.size() < 2) return;
  std::vector<uint8_t> dropped_vertex(w.nv(), 0);
  for (std::size_t f = 0; f < w.nf(); ++f)
    if (w.alive[f] && comp.of_face[f] != comp.largest) {
      w.kill(f);
      for (int k = 0; k < 3; ++k) dropped_vertex[w.T[3 * f + k]] = 1;
    }
  if (removed) {
    std::vector<uint32_t> roots;
    for (const auto& [r, a] : comp.area)
      if (r != comp.largest) roots.push_back(r);
    std::sort(roots.begin(), roots.end(), [&](uint32_t a, uint32_t b) {
      return comp.area[a] != comp.area[b] ? comp.area[a] > comp.area[b] : a < b;
    });
    for (uint32_t r : roots) removed->push_back({comp.faces[r], comp.area[r]});
  }
  // Native edges of dropped pieces are gone with them, not holes to restore.
  std::vector<uint8_t> used(w.nv(), 0);
  for (std::size_t f = 0; f < w.nf(); ++f)
    if (w.alive[f]) used[w.T[3 * f]] = used[w.T[3 * f + 1]] = used[w.T[3 * f + 2]] = 1;
  for (auto it = w.native.begin(); it != w.native.end();) {
    const uint32_t a = uint32_t(*it >> 32), b = uint32_t(*it);
    if ((dropped_vertex[a] && !used[a]) || (dropped_vertex[b] && !used[b])) {
      it = w.native.erase(it);
      ++w.native_lost;
    }
    else ++it;
  }
}

void select_component(Work& w, const CleanOptions& opt, CleanLog& log) {
  log.components_in = find_components(w).area.size();
  if (w.keep_all) return;
  log.median_edge_length = median_edge_length(w);
  log.join_tolerance = opt.join_tolerance_edges * log.median_edge_length;
  const uint64_t snapped = join_close_components(w, log.join_tolerance, log);
  if (snapped > 0) {
    log.vertices_snapped = snapped;
    // Snapping can make faces collapse, coincide or meet non-manifoldly: run stages 1-2 again.
    drop_repeated_and_duplicates(w, log);
    repair_topology(w, log);
  }
  keep_largest_component(w, &log.removed_components);
}

void tag_native_boundaries(Work& w, CleanLog& log, EdgeMap* edges_out) {
  // Native: a boundary edge now that was already a boundary edge of the welded input (so edges
  // opened by dropping faces at non-manifold edges are not native and get filled), or one exposed
  // by widening a native hole at a pinch.
  EdgeMap em;
  em.build(w.T, &w.alive);
  UnionFind loops(w.nv());
  std::vector<uint8_t> on(w.nv(), 0);
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i != 1) return;
    const uint32_t h = em.entries()[i].he;
    const uint32_t a = w.T[h], b = w.T[next_corner(h)];
    if (!w.input_boundary.count(edge_key(w.base[a], w.base[b])) && !w.pinch_exposed.count(directed_key(w.base[a], w.base[b])))
      return;
    w.native.insert(directed_key(a, b));
    on[a] = on[b] = 1;
    loops.unite(a, b);
  });
  log.native_boundary_edges = w.native.size();
  for (uint32_t v = 0; v < w.nv(); ++v)
    if (on[v] && loops.find(v) == v) ++log.native_boundary_loops;
  if (edges_out) *edges_out = std::move(em);
}

std::vector<std::vector<uint32_t>> coincident_groups(const Work& w) {
  std::vector<uint8_t> used(w.nv(), 0);
  for (std::size_t f = 0; f < w.nf(); ++f)
    if (w.alive[f]) used[w.T[3 * f]] = used[w.T[3 * f + 1]] = used[w.T[3 * f + 2]] = 1;
  // Stage 1 welded every coincident pair of the input, so only split copies and the vertices
  // they were copied from can coincide.
  std::vector<uint8_t> candidate(w.nv(), 0);
  for (uint32_t v = 0; v < w.nv(); ++v)
    if (w.base[v] != v) candidate[v] = candidate[w.base[v]] = 1;
  std::vector<uint32_t> order;
  for (uint32_t v = 0; v < w.nv(); ++v)
    if (used[v] && candidate[v]) order.push_back(v);
  return group_by_position(w.P.data(), std::move(order));
}

// A pinch: after splitting, two fans of one surface still meet at one point (two copies at the
// same coordinates in the kept component). Nothing joins them without inventing surface, so the
// smaller fan's faces at that point are removed: the native hole they border widens by those
// faces, and the edges this exposes are native too (they must not be "restored" by filling).
void resolve_pinches(Work& w, CleanLog& log) {
  constexpr int kMaxPasses = 8;  // each pass can expose a new pinch one ring further out; rare
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    const auto groups = coincident_groups(w);
    if (groups.empty()) return;
    EdgeMap before;
    before.build(w.T, &w.alive);
    // A copy that touches a created hole (a boundary edge that was not a boundary in the input) is
    // left alone: filling that hole joins the fans, and the loop welds the copies back.
    std::vector<uint8_t> touches_created(w.nv(), 0);
    before.for_each_edge([&](std::size_t i, std::size_t j) {
      if (j - i != 1) return;
      const uint32_t h = before.entries()[i].he, a = w.T[h], b = w.T[next_corner(h)];
      // (An edge an earlier pass exposed at a pinch is native, not created.)
      if (!w.input_boundary.count(edge_key(w.base[a], w.base[b])) && !w.pinch_exposed.count(directed_key(w.base[a], w.base[b])))
        touches_created[a] = touches_created[b] = 1;
    });
    std::vector<uint8_t> extra(w.nv(), 0);
    // In a cluster, a pinch with a frozen face at it cannot be widened whole here: it goes to the
    // border band with two vertex rings (defer_blocked_defects), which widens it and decides the
    // native edges there.
    std::vector<uint8_t> at_frozen;
    if (w.defer_blocked && !w.frozen.empty() && !groups.empty()) {
      at_frozen.assign(w.nv(), 0);
      for (std::size_t f = 0; f < w.nf(); ++f)
        if (w.alive[f] && w.is_frozen(f)) at_frozen[w.T[3 * f]] = at_frozen[w.T[3 * f + 1]] = at_frozen[w.T[3 * f + 2]] = 1;
    }
    std::vector<uint8_t> defer_at;
    for (const auto& g : groups) {
      bool created = false, frozen = false;
      for (uint32_t v : g) created |= touches_created[v] != 0, frozen |= !at_frozen.empty() && at_frozen[v];
      if (created) continue;
      if (frozen) {
        if (defer_at.empty()) defer_at.assign(w.nv(), 0);
        for (uint32_t v : g) defer_at[v] = 1;
        continue;
      }
      for (std::size_t k = 1; k < g.size(); ++k) extra[g[k]] = 1;
      log.pinch_vertices += g.size() - 1;
    }
    if (!defer_at.empty()) {
      std::vector<uint32_t> seeds;
      for (std::size_t f = 0; f < w.nf(); ++f)
        if (w.alive[f] && (defer_at[w.T[3 * f]] || defer_at[w.T[3 * f + 1]] || defer_at[w.T[3 * f + 2]]))
          seeds.push_back(static_cast<uint32_t>(f));
      defer_with_rings(w, std::move(seeds));
    }
    uint64_t removed = 0;
    for (std::size_t f = 0; f < w.nf(); ++f)
      if (w.alive[f] && !w.is_frozen(f) && (extra[w.T[3 * f]] || extra[w.T[3 * f + 1]] || extra[w.T[3 * f + 2]])) {
        w.kill(f);
        w.pinch_removed.push_back(static_cast<uint32_t>(f));
        ++removed;
      }
    if (removed == 0) return;
    log.pinch_faces_removed += removed;
    EdgeMap after;
    after.build(w.T, &w.alive);
    after.for_each_edge([&](std::size_t i, std::size_t j) {
      if (j - i != 1) return;
      auto [lo, hi] = before.find(uint32_t(after.entries()[i].key >> 32), uint32_t(after.entries()[i].key));
      if (hi - lo == 1) return;  // was a boundary edge already
      const uint32_t h = after.entries()[i].he;
      w.pinch_exposed.insert(directed_key(w.base[w.T[h]], w.base[w.T[next_corner(h)]]));
    });
    log.nonmanifold_vertices_split += split_nonmanifold_vertices(w);
    keep_largest_component(w, &log.removed_components);
  }
}

}  // namespace gravifix::clean_detail
