// Patch refinement after P. Liepa, "Filling holes in meshes", Eurographics Symposium on Geometry
// Processing 2003, section 4 ("Refinement"):
//   1. sigma(v) of each loop vertex v = mean length of its edges outside the patch;
//   2. the patch mesh starts as the hole triangulation;
//   3. for each patch triangle (i, j, k) with centroid c, sigma(c) = mean of the corners' sigma:
//      if alpha * |c - v_m| > sigma(c) and alpha * |c - v_m| > sigma(v_m) for every m in {i, j, k},
//      replace it by (c, j, k), (i, c, k), (i, j, c) and relax the edges (i, j), (j, k), (k, i);
//   4. if step 3 split nothing, stop;
//   5.-7. relax all interior patch edges until none is swapped, then go to step 3.
// The idea: a triangle is split when its centroid is farther from each corner than the local
// edge length says it should be, so the new vertices sample the patch about as densely as the
// mesh around the hole is sampled, and the scale blends from the rim inwards.
//
// Implementation notes.
//  - The patch is held as triangles of local vertex ids (loop vertices first, then new ones) and,
//    per half-edge (3 * triangle + corner, the edge from that corner to the next), its twin: the
//    half-edge of the neighbour triangle, or none on the rim. The input is checked to be an
//    oriented manifold in its edges; splits and flips keep it so and update the twins locally, so
//    no hash table is touched after setup (with a directed-edge hash map, its cache misses made
//    a 140k-triangle patch about 5x slower).
//    Loop edges get no twin, so they are never flipped, even when a loop that passes a vertex twice
//    runs along the same edge in both directions.
//  - Relaxing is a worklist of half-edges: a flip pushes the four edges of its quad, whose
//    Delaunay status is the only one it can change. A stale entry (its triangle changed since)
//    just tests some edge that is also queued, so the list empties at a fixpoint of the test
//    (up to a flip that was refused because the new edge existed, and whose blocker a later flip
//    elsewhere removed; the full relaxation after every pass picks those up).
//  - Locally Delaunay: the angles a at c and b at d opposite edge (a, b) satisfy a + b <= pi. With
//    a, b in [0, pi] this is sin(a + b) >= 0, i.e. cos(a) sin(b) + sin(a) cos(b) >= 0, which needs
//    no acos and stays well defined when one triangle is degenerate (sin = 0). The test carries a
//    relative tolerance so that cocircular quads (every quad of a regular polygon's triangulation)
//    are left alone instead of being decided by rounding.
//  - A flip never joins two loop vertices, so one end of the new edge is a new vertex; new vertices
//    are interior with one closed fan, and walking that fan tells whether the edge already exists.
//  - On a curved patch the angle criterion does not guarantee that flipping terminates (flips
//    change the surface), so every relaxation has a flip budget. No test reaches it, planar or
//    curved; if one is reached the relaxation just stops early: the patch stays valid, only less
//    Delaunay.
#include "patch_refine.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "exact_predicates.hpp"
#include "vec3.hpp"

namespace gravifix {
namespace {

constexpr uint32_t kNone = UINT32_MAX;
/// Flip only when sin(a + b) < -kFlipTolerance (relative to the edge vectors' lengths): far above
/// the rounding of the test, far below any angle that matters for triangle quality.
constexpr double kFlipTolerance = 1e-10;
/// Flip budgets: after one split (its local relaxation; the full relaxation follows the pass) and
/// per triangle for a full relaxation. A typical split needs a handful of flips and a full
/// relaxation none, so only flips cycling on a curved patch are expected to exhaust them.
constexpr std::size_t kSplitFlipBudget = 256;
constexpr std::size_t kFlipsPerTriangle = 16;

inline uint64_t directed_key(uint32_t a, uint32_t b) { return (static_cast<uint64_t>(a) << 32) | b; }
inline uint64_t undirected_key(uint32_t a, uint32_t b) { return a < b ? directed_key(a, b) : directed_key(b, a); }

using Tri = std::array<uint32_t, 3>;

class Refiner {
 public:
  /// Builds the local patch; false when the input is not safely refinable (see the header).
  bool init(const double* positions, const std::vector<uint32_t>& loop, const std::vector<double>& loop_scale,
            const std::vector<Tri>& patch) {
    if (loop.size() < 3 || patch.empty()) return false;
    std::unordered_map<uint32_t, uint32_t> local;
    local.reserve(2 * loop.size());
    std::vector<double> scale_sum;
    std::vector<uint32_t> scale_count;
    double valid_sum = 0;
    std::size_t valid_count = 0;
    std::vector<uint32_t> loop_local(loop.size());
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const auto [it, inserted] = local.emplace(loop[i], static_cast<uint32_t>(global_.size()));
      if (inserted) {
        const double* q = positions + 3 * static_cast<std::size_t>(loop[i]);
        if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) return false;
        xyz_.insert(xyz_.end(), {q[0], q[1], q[2]});
        global_.push_back(loop[i]);
        scale_sum.push_back(0);
        scale_count.push_back(0);
      }
      loop_local[i] = it->second;
      const double s = i < loop_scale.size() ? loop_scale[i] : 0.0;
      if (std::isfinite(s) && s > 0) {
        scale_sum[it->second] += s, ++scale_count[it->second];
        valid_sum += s, ++valid_count;
      }
    }
    if (valid_count == 0) return false;
    num_loop_ = static_cast<uint32_t>(global_.size());
    const double fallback = valid_sum / static_cast<double>(valid_count);
    sigma_.resize(num_loop_);
    for (uint32_t v = 0; v < num_loop_; ++v)
      sigma_[v] = scale_count[v] ? scale_sum[v] / scale_count[v] : fallback;

    std::unordered_set<uint64_t> loop_edges;  // undirected, local ids
    loop_edges.reserve(2 * loop.size());
    for (std::size_t i = 0; i < loop.size(); ++i)
      loop_edges.insert(undirected_key(loop_local[i], loop_local[(i + 1) % loop.size()]));

    tri_.reserve(patch.size());
    std::unordered_map<uint64_t, uint32_t> half;  // directed edge -> half-edge, to find the twins
    half.reserve(4 * patch.size());
    for (const Tri& t : patch) {
      Tri lt{};
      for (int c = 0; c < 3; ++c) {
        const auto it = local.find(t[c]);
        if (it == local.end()) return false;
        lt[c] = it->second;
      }
      if (lt[0] == lt[1] || lt[1] == lt[2] || lt[0] == lt[2]) return false;
      const uint32_t base = static_cast<uint32_t>(3 * tri_.size());
      for (uint32_t c = 0; c < 3; ++c)
        if (!half.emplace(directed_key(lt[c], lt[(c + 1) % 3]), base + c).second) return false;
      tri_.push_back(lt);
    }
    twin_.assign(3 * tri_.size(), kNone);
    for (uint32_t h = 0; h < twin_.size(); ++h) {
      const uint32_t a = origin(h), b = dest(h);
      if (loop_edges.count(undirected_key(a, b))) continue;  // loop edges stay rim edges
      const auto it = half.find(directed_key(b, a));
      if (it != half.end()) twin_[h] = it->second;
    }
    return true;
  }

  void refine(const PatchRefineOptions& options, uint32_t max_new) {
    const double alpha = options.density;
    uint32_t added = 0;
    while (added < max_new) {
      bool split_any = false;
      const std::size_t pass_end = tri_.size();  // triangles made in this pass wait for the next
      for (std::size_t t = 0; t < pass_end && added < max_new; ++t) {
        if (!try_split(static_cast<uint32_t>(t), alpha)) continue;
        ++added;
        split_any = true;
        relax(kSplitFlipBudget);
      }
      if (!split_any) break;  // Liepa's step 4: nothing split, so nothing to relax either
      // Steps 5-7: relax every interior edge. This reaches what the local relaxations after the
      // splits did not: edges of the input triangulation that no split touched, and any
      // relaxation its budget cut short. One half-edge per edge (the test is symmetric), popped
      // in increasing order.
      for (std::size_t h = twin_.size(); h-- > 0;)
        if (twin_[h] != kNone && twin_[h] > h) stack_.push_back(static_cast<uint32_t>(h));
      relax(kFlipsPerTriangle * tri_.size() + 1024);
    }
  }

  void fair(uint32_t iterations) {
    const uint32_t nv = static_cast<uint32_t>(global_.size());
    if (iterations == 0 || nv == num_loop_) return;
    // Neighbour lists (CSR) of the new vertices; an interior edge is seen from both triangles.
    std::vector<std::pair<uint32_t, uint32_t>> pairs;
    pairs.reserve(6 * tri_.size());
    for (const Tri& t : tri_)
      for (int c = 0; c < 3; ++c) {
        const uint32_t a = t[c], b = t[(c + 1) % 3];
        if (a >= num_loop_) pairs.emplace_back(a, b);
        if (b >= num_loop_) pairs.emplace_back(b, a);
      }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    std::vector<std::size_t> begin(nv + 1, 0);
    for (const auto& pr : pairs) ++begin[pr.first + 1];
    for (uint32_t v = 0; v < nv; ++v) begin[v + 1] += begin[v];
    for (uint32_t it = 0; it < iterations; ++it)
      for (uint32_t v = num_loop_; v < nv; ++v) {
        const std::size_t b = begin[v], e = begin[v + 1];
        if (b == e) continue;
        Vec3 sum;
        for (std::size_t k = b; k < e; ++k) sum = sum + at(pairs[k].second);
        const double inv = 1.0 / static_cast<double>(e - b);
        xyz_[3 * v] = sum.x * inv, xyz_[3 * v + 1] = sum.y * inv, xyz_[3 * v + 2] = sum.z * inv;
      }
  }

  RefinedPatch result(uint32_t first_new_id) const {
    RefinedPatch out;
    out.new_positions.assign(xyz_.begin() + 3 * static_cast<std::ptrdiff_t>(num_loop_), xyz_.end());
    out.triangles.resize(tri_.size());
    for (std::size_t t = 0; t < tri_.size(); ++t)
      for (int c = 0; c < 3; ++c) {
        const uint32_t v = tri_[t][c];
        out.triangles[t][c] = v < num_loop_ ? global_[v] : first_new_id + (v - num_loop_);
      }
    return out;
  }

 private:
  const double* p(uint32_t v) const { return &xyz_[3 * static_cast<std::size_t>(v)]; }
  Vec3 at(uint32_t v) const { return {xyz_[3 * v], xyz_[3 * v + 1], xyz_[3 * v + 2]}; }

  static uint32_t next(uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
  static uint32_t prev(uint32_t h) { return h % 3 == 0 ? h + 2 : h - 1; }
  uint32_t origin(uint32_t h) const { return tri_[h / 3][h % 3]; }
  uint32_t dest(uint32_t h) const { return tri_[h / 3][(h % 3 + 1) % 3]; }

  /// Makes h and g twins (either may be kNone: the other then becomes a rim half-edge).
  void pair(uint32_t h, uint32_t g) {
    if (h != kNone) twin_[h] = g;
    if (g != kNone) twin_[g] = h;
  }

  /// Whether new vertex v (interior, so its fan is closed) already has an edge to w. `start` is a
  /// half-edge out of v.
  bool has_edge(uint32_t start, uint32_t w) const {
    uint32_t h = start;
    for (std::size_t guard = 0; guard < tri_.size(); ++guard) {
      if (dest(h) == w) return true;
      const uint32_t g = twin_[prev(h)];  // the next half-edge out of v, one triangle over
      if (g == kNone) return false;       // cannot happen for an interior vertex; stay safe
      h = g;
      if (h == start) return false;
    }
    return false;
  }

  /// Liepa's step 3 for one triangle: split at the centroid if the density test holds and none of
  /// the three parts is exactly degenerate (possible for a sliver, whose rounded centroid can land
  /// on a side). Queues the triangle's old edges for relaxing.
  bool try_split(uint32_t t, double alpha) {
    const auto [i, j, k] = tri_[t];
    const Vec3 pi = at(i), pj = at(j), pk = at(k);
    const double c[3] = {(pi.x + pj.x + pk.x) / 3, (pi.y + pj.y + pk.y) / 3, (pi.z + pj.z + pk.z) / 3};
    const Vec3 pc{c[0], c[1], c[2]};
    const double sc = (sigma_[i] + sigma_[j] + sigma_[k]) / 3;
    for (const uint32_t m : {i, j, k}) {
      const double d = alpha * norm(pc - at(m));
      if (!(d > sc && d > sigma_[m])) return false;
    }
    if (exact::collinear3d(p(i), p(j), c) || exact::collinear3d(p(j), p(k), c) || exact::collinear3d(p(k), p(i), c))
      return false;
    const uint32_t v = static_cast<uint32_t>(global_.size());
    xyz_.insert(xyz_.end(), {c[0], c[1], c[2]});
    global_.push_back(kNone);
    sigma_.push_back(sc);
    // t = (i, j, v), t1 = (j, k, v), t2 = (k, i, v): each keeps one old edge (with its twin).
    const uint32_t h = 3 * t, t1 = static_cast<uint32_t>(tri_.size()), h1 = 3 * t1, h2 = h1 + 3;
    const uint32_t out_jk = twin_[h + 1], out_ki = twin_[h + 2];
    tri_[t] = {i, j, v};
    tri_.push_back({j, k, v});
    tri_.push_back({k, i, v});
    twin_.resize(twin_.size() + 6, kNone);
    pair(h1, out_jk);
    pair(h2, out_ki);
    pair(h + 1, h1 + 2);   // j -> v | v -> j
    pair(h1 + 1, h2 + 2);  // k -> v | v -> k
    pair(h2 + 1, h + 2);   // i -> v | v -> i
    // The edges to the centroid are Delaunay at birth in the plane (their opposite angles are
    // parts of two angles of the old triangle), so only the old edges are queued, as in the paper.
    stack_.push_back(h);
    stack_.push_back(h1);
    stack_.push_back(h2);
    return true;
  }

  /// Flips queued edges until the queue is empty or `budget` flips were made.
  void relax(std::size_t budget) {
    while (!stack_.empty()) {
      const uint32_t h = stack_.back();
      stack_.pop_back();
      if (budget > 0 && try_flip(h)) --budget;
      if (budget == 0) stack_.clear();
    }
  }

  /// Flips the edge of half-edge h (triangle (a, b, c) with twin (b, a, d)) into (c, d) when it is
  /// not locally Delaunay and the flip is admissible (see the header); queues the quad's edges.
  bool try_flip(uint32_t h) {
    const uint32_t g = twin_[h];
    if (g == kNone) return false;  // a loop edge (or another rim edge): never flipped
    const uint32_t t1 = h / 3, t2 = g / 3;
    const uint32_t a = origin(h), b = dest(h), c = origin(prev(h)), d = origin(prev(g));
    if (t1 == t2 || c == d) return false;
    if (c < num_loop_ && d < num_loop_) return false;  // the host mesh may already hold edge (c, d)

    const Vec3 pa = at(a), pb = at(b), pc = at(c), pd = at(d);
    const Vec3 ca = pa - pc, cb = pb - pc, da = pa - pd, db = pb - pd;
    const double cos_c = dot(ca, cb), sin_c = norm(cross(ca, cb));  // both times |ca| |cb|
    const double cos_d = dot(da, db), sin_d = norm(cross(da, db));  // both times |da| |db|
    const double scale = norm(ca) * norm(cb) * norm(da) * norm(db);
    if (!(cos_c * sin_d + sin_c * cos_d < -kFlipTolerance * scale)) return false;
    // One of c, d is a new vertex; walk its fan (from c -> a, or from d -> b). After the Delaunay
    // test because it is the dearer one and almost every tested edge is Delaunay.
    if (c >= num_loop_ ? has_edge(prev(h), d) : has_edge(prev(g), c)) return false;

    if (exact::collinear3d(p(a), p(d), p(c)) || exact::collinear3d(p(d), p(b), p(c))) return false;
    // The new triangles must face the way the quad faces and not fold against each other; in the
    // plane this rejects exactly the flips of non-convex quads, which would overlap.
    const Vec3 n = cross(pb - pa, pc - pa) + cross(pa - pb, pd - pb);
    const Vec3 m1 = cross(pd - pa, pc - pa), m2 = cross(pb - pd, pc - pd);
    if (!(dot(m1, n) > 0 && dot(m2, n) > 0 && dot(m1, m2) > 0)) return false;

    // t1 = (a, d, c), t2 = (d, b, c); the outer edges keep their twins.
    const uint32_t out_bc = twin_[next(h)], out_ca = twin_[prev(h)];
    const uint32_t out_ad = twin_[next(g)], out_db = twin_[prev(g)];
    const uint32_t h1 = 3 * t1, h2 = 3 * t2;
    tri_[t1] = {a, d, c};
    tri_[t2] = {d, b, c};
    pair(h1, out_ad);
    pair(h1 + 1, h2 + 2);  // d -> c | c -> d
    pair(h1 + 2, out_ca);
    pair(h2, out_db);
    pair(h2 + 1, out_bc);
    stack_.push_back(h1);      // a -> d
    stack_.push_back(h1 + 2);  // c -> a
    stack_.push_back(h2);      // d -> b
    stack_.push_back(h2 + 1);  // b -> c
    return true;
  }

  std::vector<double> xyz_;       // local vertex positions: loop vertices, then new ones
  std::vector<uint32_t> global_;  // global id of each loop vertex (kNone for new ones)
  std::vector<double> sigma_;     // Liepa's scale attribute per local vertex
  uint32_t num_loop_ = 0;
  std::vector<Tri> tri_;          // the patch, in local ids
  std::vector<uint32_t> twin_;    // per half-edge 3 * t + c: the opposite half-edge, or kNone
  std::vector<uint32_t> stack_;   // half-edges to relax
};

}  // namespace

RefinedPatch refine_patch(const double* positions, uint32_t first_new_id, const std::vector<uint32_t>& loop,
                          const std::vector<double>& loop_scale, const std::vector<std::array<uint32_t, 3>>& patch,
                          const PatchRefineOptions& options) {
  Refiner refiner;
  if (!refiner.init(positions, loop, loop_scale, patch)) return RefinedPatch{{}, patch};
  // New ids first_new_id + k must stay below UINT32_MAX (kNoVertex elsewhere in the project).
  const uint32_t room = first_new_id >= UINT32_MAX ? 0 : UINT32_MAX - first_new_id;
  refiner.refine(options, std::min(options.max_new_vertices, room));
  refiner.fair(options.fairing_iterations);
  return refiner.result(first_new_id);
}

}  // namespace gravifix
