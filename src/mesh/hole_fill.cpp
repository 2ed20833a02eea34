// Hole triangulation after P. Liepa, "Filling holes in meshes", Eurographics Symposium on Geometry
// Processing 2003, section 3 (the minimum-weight triangulation of the boundary polygon, itself
// after Barequet & Sharir 1995).
//
// Weight of a triangulation, compared lexicographically (smaller is better):
//   1. number of exactly degenerate triangles: two equal vertex ids, or three collinear corners as
//      decided by gravifix::exact::collinear3d (no epsilon). This tier is the "infinite" weight of
//      Liepa's paper made countable, so a degenerate triangle is only chosen when every
//      triangulation of that (sub)polygon needs one, and then as few as possible;
//   2. number of new edges that repeat an existing edge, compared as unordered vertex-id pairs:
//      loop edges, split chords and the chords of pieces already triangulated (a DP cannot see
//      repeats among its own chords). Only a loop through some vertex twice can produce one, and it
//      would make that edge non-manifold;
//   3. the largest dihedral angle, i.e. the angle between the unit normals of two triangles sharing
//      an edge (0 = flat continuation, pi = folded back): between the patch and the existing face
//      across every loop edge, and between every two patch triangles across an internal edge.
//      It is stored as |u - v|^2 = 2 - 2 cos(angle) for unit normals u, v: monotone in the angle,
//      so the optimum is the same, no acos in the inner loop, and, unlike 1 - dot(u, v), it keeps
//      full relative precision for small angles, where nearly flat patches are decided;
//   4. the total area.
// The weight of a sub-polygon (i, k) is the minimum over its middle vertex m of the combination of
// (i, m), (m, k) and triangle (i, m, k): tiers 1, 2 and 4 add, tier 3 takes the maximum, and the
// triangle's dihedral angles are taken against the stored best triangles of (i, m) and (m, k) or,
// on loop edges, the existing faces (Liepa 2003, section 3). Tiers 1 and 2 come first and add, so
// their totals are the true minimum over all triangulations; for tiers 3 and 4 the result is
// Liepa's recurrence rather than the global optimum, because a sub-polygon's best triangulation is
// chosen without the triangle its parent will put against its chord.
//
// Long loops: a piece with more than max_exact_vertices vertices is cut by one chord (a, b) into two
// pieces, recursively, until every piece is small enough for the DP. The chord joins the two loop
// vertices that are closest in space among the pairs at least max(2, n/4) apart along the piece in
// both directions, so each part keeps at least a quarter of the vertices (recursion depth
// O(log n)) and holes with a narrow waist are cut at the waist. Pairs with equal vertex ids and
// pairs that are already a boundary edge are not used as chords. Up to kExhaustiveSplit vertices
// every pair is tried (O(n^2)); beyond that, a grid of about kSplitSamples evenly spaced vertices
// per side is searched and the best sampled pair is refined in its neighbourhood, so a split costs
// O(kSplitSamples^2 + (n / kSplitSamples)^2); the whole fill is then about
// O(n * max_exact_vertices^2) (about 3-4 s for 100k vertices, dominated by the DPs). The piece cut off
// first is triangulated first, and its triangle on the chord serves as the "existing face" for the
// dihedral term of the second piece.
#include "hole_fill.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <unordered_set>
#include <utility>

#include "exact_predicates.hpp"
#include "vec3.hpp"

namespace gravifix {
namespace {

/// Up to this piece length the split chord is the exact closest admissible pair.
constexpr std::size_t kExhaustiveSplit = 2048;
/// Candidate vertices per side of the sampled split search for longer pieces.
constexpr std::size_t kSplitSamples = 1024;

inline Vec3 sub(const double* a, const double* b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

/// Dihedral measure |u - v|^2 between two unit normals; a zero vector stands for "no neighbour"
/// (no existing face, or a degenerate one whose normal means nothing) and contributes nothing.
inline double dihedral(const Vec3& u, const Vec3& v) {
  if (is_zero(u) || is_zero(v)) return 0.0;
  const Vec3 d{u.x - v.x, u.y - v.y, u.z - v.z};
  return dot(d, d);
}

inline uint64_t undirected_key(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<uint64_t>(a) << 32) | b;
}

/// Tiers 1 and 2 of the weight packed in one integer (degenerate count in the high half) so that
/// they add and compare in one operation; counts are far below 2^32 for any piece the DP sees.
constexpr uint64_t kDegenerate = uint64_t{1} << 32;
constexpr uint64_t kDuplicateEdge = 1;

/// Weight of a sub-polygon's best triangulation (tiers as at the top of the file) and the unit
/// normal of its triangle on the sub-polygon's chord, which the enclosing triangle is compared with.
struct Cell {
  uint64_t pen = 0;
  double ang = 0;
  double area = 0;
  Vec3 normal{};
};

/// One polygon handed to the DP or the splitter: loop positions (indices into HoleLoop::vertices,
/// so that a vertex id the loop passes twice still names two distinct polygon corners) and, for
/// each edge pos[j] -> pos[j+1], the vertex id of the third corner of the face across it.
struct Piece {
  std::vector<uint32_t> pos;
  std::vector<uint32_t> opposite;
};

class HoleFiller {
 public:
  HoleFiller(const double* positions, const HoleLoop& loop, const HoleFillOptions& options,
             const std::vector<std::pair<uint32_t, uint32_t>>* mesh_edges)
      : p_(positions), ids_(loop.vertices), max_exact_(std::max<uint32_t>(3, options.max_exact_vertices)) {
    const std::size_t n = ids_.size();
    // With distinct ids no new edge can repeat an existing one: every piece is a cyclic
    // subsequence of the loop, so two of its corners joined by a loop edge or an earlier chord are
    // adjacent in it and never a candidate chord. Only a loop through a vertex twice needs the set.
    std::vector<uint32_t> sorted(ids_);
    std::sort(sorted.begin(), sorted.end());
    repeats_ = std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end() || (mesh_edges && !mesh_edges->empty());
    if (repeats_)
      for (std::size_t i = 0; i < n; ++i) add_existing_edge(ids_[i], ids_[(i + 1) % n]);
    if (mesh_edges)
      for (const auto& [a, b] : *mesh_edges) add_existing_edge(a, b);
  }

  std::vector<std::array<uint32_t, 3>> run(const HoleLoop& loop) {
    const std::size_t n = ids_.size();
    Piece whole;
    whole.pos.resize(n);
    whole.opposite.assign(n, kNoVertex);
    for (std::size_t i = 0; i < n; ++i) {
      whole.pos[i] = static_cast<uint32_t>(i);
      if (i < loop.opposite.size()) whole.opposite[i] = loop.opposite[i];  // tolerate a short array
    }
    out_.reserve(n - 2);
    fill(whole);
    std::vector<std::array<uint32_t, 3>> tris(out_.size());
    for (std::size_t t = 0; t < out_.size(); ++t)
      for (int c = 0; c < 3; ++c) tris[t][c] = ids_[out_[t][c]];
    return tris;
  }

 private:
  void add_existing_edge(uint32_t a, uint32_t b) {
    if (repeats_) existing_edges_.insert(undirected_key(a, b));
  }
  bool is_existing_edge(uint32_t a, uint32_t b) const {
    return repeats_ && existing_edges_.count(undirected_key(a, b)) != 0;
  }

  const double* point(uint32_t id) const { return p_ + 3 * static_cast<std::size_t>(id); }

  /// Unit normal of triangle (a, b, c) (counter-clockwise), or zero when it is degenerate.
  Vec3 unit_normal(uint32_t a, uint32_t b, uint32_t c) const {
    if (a == b || b == c || a == c) return {};
    const double *pa = point(a), *pb = point(b), *pc = point(c);
    if (exact::collinear3d(pa, pb, pc)) return {};
    const Vec3 nrm = cross(sub(pb, pa), sub(pc, pa));
    const double len = std::sqrt(dot(nrm, nrm));
    if (!(len > 0) || !std::isfinite(len)) return {};  // underflow/overflow: no usable direction
    return {nrm.x / len, nrm.y / len, nrm.z / len};
  }

  void fill(const Piece& piece) {
    const std::size_t n = piece.pos.size();
    if (n < 3) return;
    if (n <= max_exact_) {
      dp(piece);
      return;
    }
    const auto [a, b] = choose_split(piece);
    const uint32_t ida = ids_[piece.pos[a]], idb = ids_[piece.pos[b]];
    add_existing_edge(ida, idb);

    // First part: pos[a..b], closed by the chord b -> a; nothing is known across the chord yet.
    const std::size_t first_begin = out_.size();
    {
      Piece first;  // scoped: freed before the second part recurses
      first.pos.assign(piece.pos.begin() + a, piece.pos.begin() + b + 1);
      first.opposite.assign(piece.opposite.begin() + a, piece.opposite.begin() + b);
      first.opposite.push_back(kNoVertex);
      fill(first);
    }

    // The triangle of the first part holding the halfedge b -> a is the face across the chord of
    // the second part, which runs a -> b (orientations agree, as for any loop edge).
    uint32_t across = kNoVertex;
    const uint32_t pa = piece.pos[a], pb = piece.pos[b];
    for (std::size_t t = first_begin; t < out_.size() && across == kNoVertex; ++t)
      for (int c = 0; c < 3; ++c)
        if (out_[t][c] == pb && out_[t][(c + 1) % 3] == pa) across = ids_[out_[t][(c + 2) % 3]];

    // Second part: pos[b..n-1], pos[0..a], closed by the chord a -> b.
    Piece second;
    second.pos.assign(piece.pos.begin() + b, piece.pos.end());
    second.pos.insert(second.pos.end(), piece.pos.begin(), piece.pos.begin() + a + 1);
    second.opposite.assign(piece.opposite.begin() + b, piece.opposite.end());
    second.opposite.insert(second.opposite.end(), piece.opposite.begin(), piece.opposite.begin() + a);
    second.opposite.push_back(across);
    fill(second);
  }

  /// The split chord (a < b, piece positions) described at the top of the file.
  std::pair<std::size_t, std::size_t> choose_split(const Piece& piece) {
    const std::size_t n = piece.pos.size();
    const std::size_t min_sep = std::max<std::size_t>(2, n / 4);
    coords_.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const double* q = point(ids_[piece.pos[i]]);
      coords_[3 * i] = q[0], coords_[3 * i + 1] = q[1], coords_[3 * i + 2] = q[2];
    }
    double best = INFINITY;
    std::size_t best_a = 0, best_b = n / 2;  // fallback when no pair is admissible
    // Tries pair (a, b), a < b; the admissibility test (hash look-up) only runs for a pair that
    // would improve the best so far, which keeps the exhaustive scan a tight distance loop.
    auto consider = [&](std::size_t a, std::size_t b) {
      const std::size_t sep = b - a;
      if (sep < min_sep || n - sep < min_sep) return;
      const double dx = coords_[3 * a] - coords_[3 * b], dy = coords_[3 * a + 1] - coords_[3 * b + 1],
                   dz = coords_[3 * a + 2] - coords_[3 * b + 2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (!(d2 < best)) return;
      const uint32_t ia = ids_[piece.pos[a]], ib = ids_[piece.pos[b]];
      if (ia == ib || is_existing_edge(ia, ib)) return;
      best = d2, best_a = a, best_b = b;
    };
    if (n <= kExhaustiveSplit) {
      for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = a + min_sep; b + min_sep <= n + a && b < n; ++b) consider(a, b);
      return {best_a, best_b};
    }
    const std::size_t stride = (n + kSplitSamples - 1) / kSplitSamples;
    for (std::size_t a = 0; a < n; a += stride)
      for (std::size_t b = a + stride; b < n; b += stride) consider(a, b);
    // No admissible sampled pair needs a loop made almost only of repeated ids; the fallback chord
    // then costs degenerate triangles, while a full scan here would be quadratic in n.
    if (!std::isfinite(best)) return {best_a, best_b};
    // Refine around the sampled winner: every pair within one stride of it on both sides.
    const std::size_t ca = best_a, cb = best_b;
    for (std::size_t a = ca - std::min(ca, stride); a <= std::min(n - 1, ca + stride); ++a)
      for (std::size_t b = cb - std::min(cb, stride); b <= std::min(n - 1, cb + stride); ++b)
        if (a < b) consider(a, b);
    return {best_a, best_b};
  }

  /// Liepa's O(n^3) minimum-weight triangulation of one piece; appends its n-2 triangles.
  void dp(const Piece& piece) {
    const std::size_t n = piece.pos.size();
    const auto id = [&](std::size_t i) { return ids_[piece.pos[i]]; };

    // Normals of the existing faces across the piece edges: the face (pos[j+1], pos[j], opposite)
    // runs the edge the other way, so its normal is directly comparable with the patch's.
    edge_normal_.assign(n, Vec3{});
    for (std::size_t j = 0; j < n; ++j)
      if (piece.opposite[j] != kNoVertex) edge_normal_[j] = unit_normal(id((j + 1) % n), id(j), piece.opposite[j]);

    // Best weight of each sub-polygon (i, k), i < k; (i, i+1) is a bare edge of weight zero. The
    // cells are stored twice, row-major (i, m) and column-major (m, k), so that the inner loop over
    // m reads both operands sequentially.
    const std::size_t cells = n * n;
    by_row_.assign(cells, Cell{});
    by_col_.assign(cells, Cell{});
    best_.assign(cells, 0);

    for (std::size_t gap = 2; gap < n; ++gap) {
      for (std::size_t i = 0; i + gap < n; ++i) {
        const std::size_t k = i + gap;
        const uint32_t vi = id(i), vk = id(k);
        const double *pi = point(vi), *pk = point(vk);
        const Vec3 ek = sub(pk, pi);
        const bool closing = (i == 0 && k == n - 1);  // the triangle on loop edge n-1 -> 0
        const Cell* left = &by_row_[i * n];           // left[m]  = cell (i, m)
        const Cell* right = &by_col_[k * n];          // right[m] = cell (m, k)
        Cell best{UINT64_MAX, INFINITY, INFINITY, {}};
        std::size_t best_m = i + 1;
        for (std::size_t m = i + 1; m < k; ++m) {
          const Cell& l = left[m];
          const Cell& r = right[m];
          // Lower bounds before any geometry: the triangle can only add to the penalty, raise the
          // angle and add area, so a candidate already behind the best so far is skipped before
          // its normal and the exact test are computed.
          uint64_t pen = l.pen + r.pen;
          if (pen > best.pen) continue;
          double ang = std::max(l.ang, r.ang);
          double area = l.area + r.area;
          if (pen == best.pen && (ang > best.ang || (ang == best.ang && area >= best.area))) continue;

          const uint32_t vm = id(m);
          const double* pm = point(vm);
          const Vec3 em = sub(pm, pi);
          const Vec3 nrm = cross(em, ek);
          // Degeneracy is decided exactly: a component of (pm-pi) x (pk-pi) above its rounding
          // bound (the orient2d filter of exact_predicates.cpp, 5 eps times the permanent, here
          // with margin) proves the corners are not collinear; otherwise the exact predicate
          // decides. Equal ids are degenerate whatever the coordinates.
          const bool certainly_proper =
              std::abs(nrm.x) > 8e-16 * (std::abs(em.y * ek.z) + std::abs(em.z * ek.y)) ||
              std::abs(nrm.y) > 8e-16 * (std::abs(em.z * ek.x) + std::abs(em.x * ek.z)) ||
              std::abs(nrm.z) > 8e-16 * (std::abs(em.x * ek.y) + std::abs(em.y * ek.x));
          const bool degenerate = vi == vm || vm == vk || vi == vk ||
                                  (!certainly_proper && exact::collinear3d(pi, pm, pk));
          const double len = std::sqrt(dot(nrm, nrm));
          Vec3 u{};
          if (degenerate) {
            pen += kDegenerate;
            if (pen > best.pen) continue;
          } else if (len > 0 && std::isfinite(len)) {
            const double inv = 1.0 / len;
            u = {nrm.x * inv, nrm.y * inv, nrm.z * inv};
          }
          ang = std::max(ang, dihedral(u, m == i + 1 ? edge_normal_[i] : l.normal));
          ang = std::max(ang, dihedral(u, k == m + 1 ? edge_normal_[m] : r.normal));
          if (closing) ang = std::max(ang, dihedral(u, edge_normal_[n - 1]));
          area += 0.5 * len;
          if (pen < best.pen || ang < best.ang || (ang == best.ang && area < best.area)) {
            best = Cell{pen, ang, area, u};
            best_m = m;
          }
        }
        // Tier 2 for the chord (i, k) does not depend on the middle vertex: added once here.
        if (!closing && is_existing_edge(vi, vk)) best.pen += kDuplicateEdge;
        by_row_[i * n + k] = best;
        by_col_[k * n + i] = best;
        best_[i * n + k] = static_cast<uint32_t>(best_m);
      }
    }

    // Read the triangles back from the stored middle vertices. The chords become existing edges
    // for the pieces still to come, so those do not repeat them either.
    stack_.clear();
    stack_.push_back({0, n - 1});
    while (!stack_.empty()) {
      const auto [i, k] = stack_.back();
      stack_.pop_back();
      const std::size_t m = best_[i * n + k];
      out_.push_back({piece.pos[i], piece.pos[m], piece.pos[k]});
      if (m - i >= 2) stack_.push_back({i, m}), add_existing_edge(id(i), id(m));
      if (k - m >= 2) stack_.push_back({m, k}), add_existing_edge(id(m), id(k));
    }
  }

  const double* p_;
  const std::vector<uint32_t>& ids_;
  const std::size_t max_exact_;
  // Unordered id pairs no new edge should repeat: loop edges, split chords, chords of finished pieces.
  std::unordered_set<uint64_t> existing_edges_;
  bool repeats_ = false;  // the loop passes some vertex id more than once
  std::vector<std::array<uint32_t, 3>> out_;  // triangles as loop positions
  // Scratch reused by every piece.
  std::vector<double> coords_;
  std::vector<Vec3> edge_normal_;
  std::vector<Cell> by_row_, by_col_;
  std::vector<uint32_t> best_;
  std::vector<std::pair<std::size_t, std::size_t>> stack_;
};

}  // namespace

std::vector<std::array<uint32_t, 3>> triangulate_hole(const double* positions, const HoleLoop& loop,
                                                      const HoleFillOptions& options,
                                                      const std::vector<std::pair<uint32_t, uint32_t>>* mesh_edges) {
  if (loop.vertices.size() < 3) return {};
  HoleFiller filler(positions, loop, options, mesh_edges);
  return filler.run(loop);
}

}  // namespace gravifix
