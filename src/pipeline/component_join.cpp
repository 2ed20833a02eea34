#include "component_join.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

namespace gravifix {

namespace {

struct HalfEdge {
  uint64_t key;  // the undirected edge
  uint32_t a, b, root;
  uint32_t rank = 0;  // of a candidate's edge: its component's place in the candidates' order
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

using Grid = std::unordered_multimap<uint64_t, uint32_t>;  // cell of side tol -> vertices in it

// Calls visit(vertex, squared distance) for each vertex of `grid` within tol of p, until it
// returns true; returns whether one did.
template <class Visit>
bool any_within(const Grid& grid, const Cells& cells, const std::function<void(uint32_t, double*)>& position,
                const double* p, Visit&& visit) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        auto [a, b] = grid.equal_range(cells.key(p, dx, dy, dz));
        for (auto it = a; it != b; ++it) {
          double q[3];
          position(it->second, q);
          const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
          if (d2 <= cells.tol * cells.tol && visit(it->second, d2)) return true;
        }
      }
  return false;
}

// The candidates' boundary edges, the largest candidates first while their boundary vertices
// fit `max_boundary_vertices`; `root_of` gets each kept boundary vertex's component. The
// candidates left out are counted in `skipped`.
std::vector<HalfEdge> candidate_boundary(const ComponentFaces& faces, uint32_t largest, const std::vector<uint32_t>& candidates,
                                         std::size_t max_boundary_vertices, std::unordered_map<uint32_t, uint32_t>& root_of,
                                         uint64_t& skipped) {
  std::unordered_map<uint32_t, std::size_t> rank;  // candidate root -> place in the order
  for (std::size_t i = 0; i < candidates.size(); ++i) rank.emplace(candidates[i], i);
  std::vector<HalfEdge> he;  // the candidates' faces are few: the caller bounds them
  faces([&](const uint32_t* v, uint32_t root) {
    if (root == largest || degenerate(v)) return;  // most faces: no lookup
    const auto it = rank.find(root);
    if (it == rank.end()) return;
    const auto r = static_cast<uint32_t>(it->second);
    for (int k = 0; k < 3; ++k) he.push_back({undirected(v[k], v[(k + 1) % 3]), v[k], v[(k + 1) % 3], root, r});
  });
  std::vector<HalfEdge> other = boundary_of(he);
  std::sort(other.begin(), other.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.rank != y.rank ? x.rank < y.rank : x.key < y.key;
  });
  for (std::size_t i = 0; i < other.size();) {
    std::size_t j = i;
    std::vector<uint32_t> verts;
    for (; j < other.size() && other[j].root == other[i].root; ++j) verts.push_back(other[j].a), verts.push_back(other[j].b);
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    if (root_of.size() + verts.size() > max_boundary_vertices) break;  // the rest: counted below
    for (uint32_t v : verts) root_of.emplace(v, other[i].root);
    i = j;
  }
  std::unordered_set<uint32_t> kept_roots;
  for (const auto& [v, r] : root_of) kept_roots.insert(r);
  std::unordered_set<uint32_t> dropped_roots;
  for (const HalfEdge& e : other)
    if (!kept_roots.count(e.root)) dropped_roots.insert(e.root);
  skipped += dropped_roots.size();
  std::erase_if(other, [&](const HalfEdge& e) { return !kept_roots.count(e.root); });
  return other;
}

// Whether a point lies within tol of one of the candidates' boundary vertices. A bitmap of coarse
// cells (at most 256 per side of their box, none smaller than tol), each marked with its
// neighbours, rules out most points in one lookup; then the exact test in cells of tol.
class NearCandidates {
 public:
  NearCandidates(const std::unordered_map<uint32_t, uint32_t>& root_of, const Cells& cells,
                 const std::function<void(uint32_t, double*)>& position)
      : cells_(cells), position_(position), bitmap_(kSide * kSide * kSide / 64, 0) {
    const double tol = cells.tol;
    for (const auto& [v, r] : root_of) {
      double p[3];
      position(v, p);
      for (int k = 0; k < 3; ++k) lo_[k] = std::min(lo_[k], p[k] - tol), hi_[k] = std::max(hi_[k], p[k] + tol);
      grid_.emplace(cells.key(p), v);
    }
    g_ = tol;
    for (int k = 0; k < 3; ++k) g_ = std::max(g_, (hi_[k] - lo_[k]) / double(kSide - 2));
    for (const auto& [v, r] : root_of) {
      double p[3];
      position(v, p);
      const int64_t x = coarse(p, 0), y = coarse(p, 1), z = coarse(p, 2);
      for (int64_t a = std::max<int64_t>(0, x - 1); a <= std::min(kSide - 1, x + 1); ++a)
        for (int64_t b = std::max<int64_t>(0, y - 1); b <= std::min(kSide - 1, y + 1); ++b)
          for (int64_t c = std::max<int64_t>(0, z - 1); c <= std::min(kSide - 1, z + 1); ++c) {
            const int64_t i = bit(a, b, c);
            bitmap_[i / 64] |= uint64_t(1) << (i % 64);
          }
    }
  }
  bool operator()(const double* p) const {
    for (int k = 0; k < 3; ++k)
      if (p[k] < lo_[k] || p[k] > hi_[k]) return false;
    const int64_t i = bit(coarse(p, 0), coarse(p, 1), coarse(p, 2));
    if (!((bitmap_[i / 64] >> (i % 64)) & 1)) return false;
    return any_within(grid_, cells_, position_, p, [](uint32_t, double) { return true; });
  }

 private:
  static constexpr int64_t kSide = 256;
  int64_t coarse(const double* p, int k) const {
    return std::clamp<int64_t>(static_cast<int64_t>((p[k] - lo_[k]) / g_), 0, kSide - 1);
  }
  static int64_t bit(int64_t x, int64_t y, int64_t z) { return (x * kSide + y) * kSide + z; }
  const Cells& cells_;
  const std::function<void(uint32_t, double*)>& position_;
  Grid grid_;
  double lo_[3] = {INFINITY, INFINITY, INFINITY}, hi_[3] = {-INFINITY, -INFINITY, -INFINITY};
  double g_ = 0;
  std::vector<uint64_t> bitmap_;
};

// The largest's boundary edges near the candidates: an edge with both ends near has all its
// faces among the faces with two or more corners near, so its face count there is its true count.
std::vector<HalfEdge> largest_boundary_near(const ComponentFaces& faces, uint32_t largest, const NearCandidates& near,
                                            const std::function<void(uint32_t, double*)>& position) {
  std::vector<HalfEdge> he;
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
  return boundary_of(he);
}

// Each candidate boundary vertex's target: the nearest boundary vertex of the largest within
// tol, ties to the lower id (as in core).
std::unordered_map<uint32_t, uint32_t> nearest_targets(const std::unordered_map<uint32_t, uint32_t>& root_of,
                                                       const std::vector<HalfEdge>& main, const Cells& cells,
                                                       const std::function<void(uint32_t, double*)>& position) {
  Grid grid;  // the largest's boundary vertices near
  for (const HalfEdge& e : main)
    for (uint32_t x : {e.a, e.b}) {
      double p[3];
      position(x, p);
      grid.emplace(cells.key(p), x);
    }
  std::unordered_map<uint32_t, uint32_t> target;
  for (const auto& [v, r] : root_of) {
    double p[3];
    position(v, p);
    double best = cells.tol * cells.tol;
    uint32_t best_v = UINT32_MAX;
    any_within(grid, cells, position, p, [&](uint32_t x, double d2) {
      if (d2 <= best && (best_v == UINT32_MAX || d2 < best || x < best_v)) best = d2, best_v = x;
      return false;
    });
    if (best_v != UINT32_MAX) target.emplace(v, best_v);
  }
  return target;
}

}  // namespace

ComponentJoin join_close_components(const ComponentFaces& faces, const std::function<void(uint32_t, double*)>& position,
                                    uint32_t largest, const std::vector<uint32_t>& candidates, double tol,
                                    std::size_t max_boundary_vertices, uint64_t& skipped) {
  ComponentJoin out;
  if (!(tol > 0) || candidates.empty()) return out;
  const Cells cells{tol};
  std::unordered_map<uint32_t, uint32_t> root_of;  // candidates' boundary vertices
  const std::vector<HalfEdge> other = candidate_boundary(faces, largest, candidates, max_boundary_vertices, root_of, skipped);
  if (other.empty()) return out;
  const NearCandidates near(root_of, cells, position);
  const std::vector<HalfEdge> main = largest_boundary_near(faces, largest, near, position);
  std::unordered_set<uint64_t> main_edges;
  for (const HalfEdge& e : main) main_edges.insert(e.key);
  const std::unordered_map<uint32_t, uint32_t> target = nearest_targets(root_of, main, cells, position);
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
