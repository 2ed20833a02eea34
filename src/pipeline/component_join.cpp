#include "component_join.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace gravifix {

namespace {

struct HalfEdge {
  uint64_t key;  // the undirected edge
  uint32_t a, b, root;
};

uint64_t undirected(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

// The half-edges whose edge appears once in `he` (boundary edges of the faces listed), by edge.
std::vector<HalfEdge> boundary_of(std::vector<HalfEdge>& he) {
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key; });
  std::vector<HalfEdge> out;
  for (std::size_t i = 0, j; i < he.size(); i = j) {
    for (j = i + 1; j < he.size() && he[j].key == he[i].key;) ++j;
    if (j - i == 1) out.push_back(he[i]);
  }
  std::vector<HalfEdge>().swap(he);
  return out;
}

// Cells of side tol: a point within tol of another lies in one of the 27 cells around it.
struct Cells {
  double tol;
  int64_t coord(double x) const { return static_cast<int64_t>(std::floor(x / tol)); }
  static uint64_t key(int64_t x, int64_t y, int64_t z) {
    return (uint64_t(x) * 73856093u) ^ (uint64_t(y) * 19349663u) ^ (uint64_t(z) * 83492791u);
  }
  uint64_t key(const double* p, int dx = 0, int dy = 0, int dz = 0) const {
    return key(coord(p[0]) + dx, coord(p[1]) + dy, coord(p[2]) + dz);
  }
};

bool degenerate(const uint32_t* v) { return v[0] == v[1] || v[1] == v[2] || v[0] == v[2]; }

}  // namespace

ComponentJoin join_close_components(const ComponentFaces& faces, const std::function<void(uint32_t, double*)>& position,
                                    uint32_t largest, const std::unordered_set<uint32_t>& candidates, double tol) {
  ComponentJoin out;
  if (!(tol > 0) || candidates.empty()) return out;
  const Cells cells{tol};

  // The candidates' boundary edges (their faces are few: the caller bounds them).
  std::vector<HalfEdge> he;
  faces([&](const uint32_t* v, uint32_t root) {
    if (degenerate(v) || !candidates.count(root)) return;
    for (int k = 0; k < 3; ++k) he.push_back({undirected(v[k], v[(k + 1) % 3]), v[k], v[(k + 1) % 3], root});
  });
  const std::vector<HalfEdge> other = boundary_of(he);
  if (other.empty()) return out;
  std::unordered_map<uint32_t, uint32_t> root_of;  // candidates' boundary vertices
  for (const HalfEdge& e : other) root_of.emplace(e.a, e.root), root_of.emplace(e.b, e.root);
  // Where the largest's faces can matter: the cells around those vertices, and their box.
  std::unordered_set<uint64_t> near_cells;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (const auto& [v, r] : root_of) {
    double p[3];
    position(v, p);
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k] - tol), hi[k] = std::max(hi[k], p[k] + tol);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) near_cells.insert(cells.key(p, dx, dy, dz));
  }
  auto near = [&](const double* p) {
    for (int k = 0; k < 3; ++k)
      if (p[k] < lo[k] || p[k] > hi[k]) return false;
    return near_cells.count(cells.key(p)) > 0;
  };

  // The largest's boundary edges near them: an edge with both ends near has all its faces among
  // the faces with two or more corners near, so its face count there is its true count.
  faces([&](const uint32_t* v, uint32_t root) {
    if (root != largest || degenerate(v)) return;
    bool at[3];
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      double p[3];
      position(v[k], p);
      n += at[k] = near(p);
    }
    if (n < 2) return;
    for (int k = 0; k < 3; ++k)
      if (at[k] && at[(k + 1) % 3]) he.push_back({undirected(v[k], v[(k + 1) % 3]), v[k], v[(k + 1) % 3], root});
  });
  const std::vector<HalfEdge> main = boundary_of(he);
  std::unordered_set<uint64_t> main_edges;
  std::unordered_multimap<uint64_t, uint32_t> grid;  // the largest's boundary vertices near
  for (const HalfEdge& e : main) {
    main_edges.insert(e.key);
    for (uint32_t x : {e.a, e.b}) {
      double p[3];
      position(x, p);
      grid.emplace(cells.key(p), x);
    }
  }

  // Each candidate boundary vertex's target: the nearest boundary vertex of the largest within
  // tol, ties to the lower id (as in core).
  std::unordered_map<uint32_t, uint32_t> target;
  for (const auto& [v, r] : root_of) {
    double p[3];
    position(v, p);
    double best = tol * tol;
    uint32_t best_v = UINT32_MAX;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto [a, b] = grid.equal_range(cells.key(p, dx, dy, dz));
          for (auto it = a; it != b; ++it) {
            double q[3];
            position(it->second, q);
            const double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
            const double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (d2 <= best && (best_v == UINT32_MAX || d2 < best || it->second < best_v)) best = d2, best_v = it->second;
          }
        }
    if (best_v != UINT32_MAX) target.emplace(v, best_v);
  }

  // Seam edges, and the components with at least two of them (one would make a hinge).
  std::unordered_map<uint32_t, uint64_t> seam_edges;
  std::unordered_set<uint32_t> on_seam;
  for (const HalfEdge& e : other) {
    const auto ta = target.find(e.a), tb = target.find(e.b);
    if (ta == target.end() || tb == target.end() || ta->second == tb->second) continue;
    if (!main_edges.count(undirected(ta->second, tb->second))) continue;
    on_seam.insert(e.a);
    on_seam.insert(e.b);
    ++seam_edges[e.root];
  }
  constexpr uint64_t kMinSeamEdges = 2;
  for (const auto& [r, n] : seam_edges)
    if (n >= kMinSeamEdges) out.joined.push_back(r);
  std::sort(out.joined.begin(), out.joined.end());
  for (uint32_t v : on_seam)
    if (std::binary_search(out.joined.begin(), out.joined.end(), root_of.at(v))) out.snaps.push_back({v, target.at(v)});
  std::sort(out.snaps.begin(), out.snaps.end());
  return out;
}

}  // namespace gravifix
