// QEM simplifier: Garland & Heckbert, "Surface Simplification Using Quadric Error Metrics",
// SIGGRAPH 1997 (area-weighted plane quadrics, greedy minimum-cost edge collapse), restricted to
// half-edge collapses (the kept vertex stays where it is, as in meshoptimizer's simplifier and
// OpenMesh's Decimater), with the boundary constraint planes of the same paper (section 6.2).
//
// Data layout follows meshoptimizer: flat per-vertex arrays, faces as a flat index list, and
// vertex->face adjacency as one arena of face ids with per-vertex offset/count/capacity, all sized
// before the loop (transparent huge pages requested for the large ones).
//
// Every vertex u carries its best collapse: the neighbour v minimising Q_u(p_v) / A_u^(1/4), A_u
// the face area whose planes Q_u holds, over the directions the static rules allow
// (best_collapse). Why not G&H's (Q_u + Q_v)(p_v): that sum integrates squared distance over the
// area, so a small bump of scan noise is cheap however far it sticks out, and the bunny's worst
// error at 10K vertices (0.1232 %) was such a bump's tip removed near the end; Q_u(p_v) / A_u
// (meshoptimizer's normalisation) is a mean squared distance and keeps it, but raises the mean
// error (+10 % geometric mean over the levels measured). The fourth root lies between the two:
// over exponents 0, 0.15, 0.2, 1/4, 0.3, 1/3, 0.4, 1/2, 0.6, 3/4 and 1 on the bunny, seven other
// real scans and the scan sample (docs/benchmarks.md) the max error falls as the exponent grows
// and the 4M sample's mean error rises (0.000827 % at 0 .. 0.000890 % at 1/2); 1/4 is the largest
// that keeps it within 2 % of G&H's. Q_v(p_v), v's error so far, is left out: it is the same for
// every vertex collapsing onto v, and kept ((Q_u + Q_v)(p_v) / (A_u + A_v)^(1/4)) it measured
// worse: bunny 0.1131 %, max error over the levels 0.92x G&H's against 0.86x. A cost then depends
// only on the removed vertex's quadric and the kept vertex's position, which after_collapse uses.
// After each collapse only v, its ring and the neighbours of ring vertices with a pending
// rejection are re-evaluated (after_collapse), most ring vertices through exact O(1) shortcuts.
// Two orders consume these:
//  - greedy: a 4-ary min-heap keyed (float cost, vertex id) with a position index, updated in
//    place, so nothing goes stale; it always collapses the globally cheapest valid candidate.
//    (A heap of directed edge candidates with lazy invalidation makes ~7 stale pops per collapse,
//    2.3x slower on the 4M-face sample.)
//  - passes (default): each pass takes the cost of the k-th cheapest candidate (k = live/4, at
//    most the distance to the next target) as a threshold and sweeps the candidates in index
//    order, collapsing each whose current cost is still under it. Same quadrics, checks and
//    one-vertex-per-collapse bookkeeping, but memory is walked in order instead of at random:
//    3.9 s vs 11-13 s for greedy from 4M faces to 100K vertices, with the same max error
//    (5.6e-14). The candidates of a pass are fixed when it starts; their costs are kept exact
//    throughout. Meshoptimizer's simplifier skips, until the next pass, every vertex near an
//    earlier collapse of the pass, because its costs go stale; ours does so in small passes
//    (kStrictBelow). In large passes only a vertex that already kept a collapse waits: 30 passes
//    instead of 44, 1.34x faster from the 4M-face sample to 100K vertices, at the same max error
//    over 21 levels of 7 generated meshes (mean 0.993x; docs/benchmarks.md).
// The simplifier works in the canonical numbering of mesh/spatial_order (vertices along a Morton
// curve, faces by their smallest corner) and maps back to the input's ids only in snapshots: a
// file's own order (shuffled, or subdivision's new vertices after the old) made the same surface
// up to 5x slower and gave other levels, since ids decide ranges, ties and walk order.
// On large meshes each pass runs on all cores (parallel_sweep): vertex-id ranges, a worker per
// range, collapses that stay inside one range; what does not goes to a second round with moved
// cuts, then to a serial sweep. In the canonical numbering a range is a compact
// patch and few collapses reach past it.
//
// A collapse u -> v removes u and the two faces on edge {u, v} (one on a boundary edge); every
// other face of u gets v in u's corner, so orientation is kept; v keeps its position, colour and
// index, and Q_v += Q_u. On the fan of u (ring c, a, b, v, x, d):
//
//     before                      after
//     (u, v, b)  (v, u, x)        removed
//     (u, b, a)  (u, a, c)        (v, b, a)  (v, a, c)
//     (u, c, d)  (u, d, x)        (v, c, d)  (v, d, x)
//
// The link condition guarantees that v was adjacent to none of c, a, d (only to b and x), so
// no edge gains a third face.
#include "qem_simplify.hpp"
#include "core/memory.hpp"

#include "mesh/vertex_normals.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

#include "intersection_guard.hpp"
#include "mesh/union_find.hpp"
#include "mesh/spatial_order.hpp"
#include "stream/mapped_file.hpp"

namespace gravifix {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// Symmetric 4x4 quadric: Q(p) = p^T A p + 2 b^T p + c (the 10 distinct entries).
struct Quadric {
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0, b0 = 0, b1 = 0, b2 = 0, c = 0;

  /// Adds w * (n.p + d)^2 for the plane n.p + d = 0 (n unit length).
  void add_plane(double nx, double ny, double nz, double d, double w) {
    a00 += w * nx * nx; a01 += w * nx * ny; a02 += w * nx * nz;
    a11 += w * ny * ny; a12 += w * ny * nz; a22 += w * nz * nz;
    b0 += w * nx * d; b1 += w * ny * d; b2 += w * nz * d;
    c += w * d * d;
  }
  void add(const Quadric& q) {
    a00 += q.a00; a01 += q.a01; a02 += q.a02; a11 += q.a11; a12 += q.a12; a22 += q.a22;
    b0 += q.b0; b1 += q.b1; b2 += q.b2; c += q.c;
  }
  double eval(const double* p) const {
    const double x = p[0], y = p[1], z = p[2];
    return x * (a00 * x + 2 * (a01 * y + a02 * z + b0)) + y * (a11 * y + 2 * (a12 * z + b1)) +
           z * (a22 * z + 2 * b2) + c;
  }
};

// Queue key: the float bits of a cost >= 0 order like the cost, and the vertex id in the low half
// breaks ties, so keys are unique and the order is deterministic.
inline uint64_t queue_key(double cost, uint32_t v) {
  const float c = static_cast<float>(cost);
  uint32_t bits;
  std::memcpy(&bits, &c, sizeof bits);
  return (uint64_t(bits) << 32) | v;
}

enum class Reject { none, boundary, boundary_loop, link, normal, needle, intersection };

inline void sub3(const double* a, const double* b, double* r) {
  r[0] = a[0] - b[0]; r[1] = a[1] - b[1]; r[2] = a[2] - b[2];
}
inline void cross3(const double* a, const double* b, double* r) {
  r[0] = a[1] * b[2] - a[2] * b[1]; r[1] = a[2] * b[0] - a[0] * b[2]; r[2] = a[0] * b[1] - a[1] * b[0];
}
inline double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Normal (twice the area vector) and sum of squared edge lengths of triangle (a, b, c).
inline void triangle_shape(const double* a, const double* b, const double* c, double* n, double& sq) {
  double ab[3], ac[3], bc[3];
  sub3(b, a, ab); sub3(c, a, ac); sub3(c, b, bc);
  cross3(ab, ac, n);
  sq = dot3(ab, ab) + dot3(ac, ac) + dot3(bc, bc);
}

// Sizes a working array to n copies of `value`, asking for transparent huge pages before the
// first touch: the arrays of a 4M-face mesh span ~600 MB, and with 4 KB pages both the page
// faults and the TLB misses of the (mostly local, but wide) accesses cost a measurable share.
template <class T>
void fill_array(std::vector<T>& a, std::size_t n, const T& value) {
  if (a.capacity() < n) {
    std::vector<T>().swap(a);
    a.reserve(n);
    advise_huge_pages(a.data(), n * sizeof(T));
  }
  a.assign(n, value);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// body(begin, end) over the parts of [0, n), grain `grain`, on all cores. Under ThreadSanitizer
// the fork and the join are announced to it: libtbb is not instrumented, so every access before
// or after the loop would be reported as racing with the loop's; races between the loop's own
// parts are still reported (the sanitizer build in docs/benchmarks.md relies on this).
template <class Body>
void parallel_parts(uint32_t n, uint32_t grain, Body&& body) {
  [[maybe_unused]] char fork = 0, join = 0;
#if defined(__SANITIZE_THREAD__)
  __tsan_release(&fork);
#endif
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, grain), [&](const tbb::blocked_range<uint32_t>& r) {
#if defined(__SANITIZE_THREAD__)
    __tsan_acquire(&fork);
#endif
    body(r.begin(), r.end());
#if defined(__SANITIZE_THREAD__)
    __tsan_release(&join);
#endif
  });
#if defined(__SANITIZE_THREAD__)
  __tsan_acquire(&join);
#endif
}

void add_rejections(SimplifyRejections& to, const SimplifyRejections& r) {
  to.locked += r.locked;
  to.boundary += r.boundary;
  to.boundary_loop += r.boundary_loop;
  to.link += r.link;
  to.normal += r.normal;
  to.needle += r.needle;
  to.intersection += r.intersection;
}

// What one worker needs of its own: scratch lists and counters. The serial code uses one; a
// parallel sweep one per chunk (see Simplifier::parallel_sweep).
struct Ctx {
  std::vector<uint32_t> scratch, ring, ring_count, ring2, ring3, link_u, link_v, seen;
  uint32_t opp[2] = {kNone, kNone};  // the last check's opposite corners of edge {u, v}
  uint64_t evaluations = 0, collapses = 0, dead_vertices = 0, dead_faces = 0;
  SimplifyRejections rejections;
  double max_error = 0;
  uint32_t chunk = kNone;            // the chunk a parallel worker owns; kNone: serial, owns all
  uint32_t lo = 0, hi = kNone;       //   its vertex ids, [lo, hi)
  std::vector<uint32_t> deferred;    // candidates left to the serial part of the pass
  std::vector<uint32_t> reevaluate;  // other chunks' vertices whose re-evaluation fell due
  std::size_t arena_at = 0, arena_end = 0;  // the worker's block of fresh adjacency slots
};

class Simplifier {
 public:
  Simplifier(const IndexedMesh& mesh, const SimplifyOptions& options) : in_(mesh), opt_(options) {}

  SimplifyResult run();

 private:
  // ---- setup ----
  void build_faces_and_positions();
  void build_adjacency();
  void build_quadrics_and_boundary();
  void build_queue();
  void plan_chunks(const std::vector<uint32_t>& cand, double shift);

  // ---- adjacency arena ----
  uint32_t* faces_of(uint32_t v) { return &adj_[adj_off_[v]]; }
  // The corner after a in face f (a is one of its corners).
  uint32_t next_corner(uint32_t f, uint32_t a) const {
    const uint32_t* t = &T_[3 * std::size_t(f)];
    return t[0] == a ? t[1] : (t[1] == a ? t[2] : t[0]);
  }
  bool place_list(Ctx& c, uint32_t v, uint32_t u, const std::vector<uint32_t>& list);
  void compact_arena(std::size_t extra);
  void remove_face_from(uint32_t w, uint32_t f);

  // ---- queue ----
  bool best_collapse(Ctx& c, uint32_t a);
  void evaluate(Ctx& c, uint32_t a);
  void publish(uint32_t a);
  uint32_t ring_position(Ctx& c, uint32_t a, uint32_t x);
  void boundary_ring(Ctx& c, uint32_t a);
  void heap_set(uint32_t v, uint64_t key);
  void heap_erase(uint32_t v);
  void sift_up(std::size_t i);
  void sift_down(std::size_t i);
  // The cost of collapsing `from` onto `to`: from's quadric at to's position, divided by the
  // fourth root of the face area that quadric carries (why: the comment at the top).
  double cost(uint32_t from, uint32_t to) const {
    const V3 p = P(to);
    return std::max(0.0, Q_[from].eval(p.x)) * cost_scale(from);
  }
  double cost_scale(uint32_t a) const {
    const double A = area_[a];
    return A > 0 ? 1.0 / std::sqrt(std::sqrt(A)) : 1.0;  // two correctly rounded roots: deterministic
  }
  // Normalised position of v, computed from the input on use (bit for bit what a stored copy
  // held: the same two operations): a stored copy was 24 bytes per vertex, 10 % of the pass.
  struct V3 {
    double x[3];
  };
  V3 P(uint32_t v) const {
    const double* q = X_.data() + 3 * std::size_t(v);
    return {{(q[0] - centre_[0]) * scale_, (q[1] - centre_[1]) * scale_, (q[2] - centre_[2]) * scale_}};
  }
  void gather_ring(uint32_t v, std::vector<uint32_t>& ring);
  bool owns(const Ctx& c, uint32_t x) const { return x >= c.lo && x < c.hi; }
  bool owns_ring(const Ctx& c, uint32_t x);
  // Whether a collapse of u moves a face the intersection guard watches.
  bool guarded(uint32_t u) const {
    if (!guard_.active()) return false;
    const uint32_t* fu = &adj_[adj_off_[u]];
    for (uint32_t i = 0, n = adj_cnt_[u]; i < n; ++i)
      if (guard_.watched(fu[i])) return true;
    return false;
  }
  void build_guard();

  // ---- collapse ----
  Reject check(Ctx& c, uint32_t u, uint32_t v, bool& boundary_edge);
  bool collapse(Ctx& c, uint32_t u, uint32_t v, bool boundary_edge);
  void after_collapse(Ctx& c, uint32_t u, uint32_t v);
  bool run_pass(std::size_t pass_size);
  bool select_pass(std::size_t pass_size, uint32_t& threshold);
  void sweep(Ctx& c, const uint32_t* cand, std::size_t n, uint32_t threshold);
  void sweep_one(Ctx& c, uint32_t u, uint32_t threshold);
  void parallel_sweep(uint32_t threshold);
  void init_queue_state();
  void emit_reached();
  void emit_final();
  void reject(Ctx& c, uint32_t u, uint32_t v, Reject r);
  void count(Ctx& c, Reject r);
  void fold(Ctx& c);

  void snapshot(SimplifyLevel& level);
  void release_work();

  const IndexedMesh& in_;
  const SimplifyOptions& opt_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();

  uint32_t nv_ = 0, nf_ = 0;
  std::vector<uint32_t> rank_;        // input vertex id -> working vertex id
  std::vector<uint32_t> face_order_;  // working face id -> input face id (kept only for face flags)
  std::vector<double> X_;             // the input's positions, in working order
  std::vector<uint8_t> locked_;       // options.locked in working order, or empty
  double centre_[3] = {0, 0, 0}, scale_ = 1;  // normalisation: (p - centre) * scale, largest extent 1
  std::vector<uint32_t> T_;           // working corners; a dead face keeps its last corners
  std::vector<uint8_t> face_alive_;   // 0 once collapsed away (or a repeated-index input face)
  std::vector<uint8_t> alive_;        // referenced by a live face
  std::vector<uint8_t> boundary_;     // on a native boundary loop (invariant: never changes)
  std::vector<uint32_t> loop_;        // boundary loop id (dense, 0 .. loops - 1) or kNone
  std::vector<uint32_t> loop_edges_;  // per loop id: its live boundary edge count
  std::vector<uint32_t> loop_chunk_;  // per loop id: the one chunk holding all its vertices, or kNone
  std::vector<uint32_t> boundary_list_;  // the boundary vertices, increasing (dead ones pruned)
  std::vector<Quadric> Q_;
  std::vector<double> area_;          // total weight of the face planes in Q_[v]: the area of v's
                                      // input faces plus that of every vertex merged into v
  std::vector<uint32_t> adj_;         // arena of face ids; v's live faces are
  std::vector<uint32_t> adj_off_;     //   adj_[adj_off_[v] .. adj_off_[v] + adj_cnt_[v])
  std::vector<uint32_t> adj_cnt_;
  std::vector<uint32_t> adj_cap_;     // slot size reserved at adj_off_[v]
  std::size_t adj_used_ = 0;          // arena entries handed out (slots included)
  std::vector<uint32_t> best_to_;     // the neighbour a vertex's best collapse keeps, or kNone
  std::vector<double> best_cost_;     //   and its cost (exact, the queue key rounds it to float)
  std::vector<uint64_t> rejected_;    // bit i: ring position i was rejected since the ring changed
  std::vector<uint8_t> was_target_;   // some neighbour's collapse onto this vertex was rejected
  std::vector<uint32_t> pass_cost_;   // pass mode: float bits of the vertex's best cost, or kNone
  std::vector<uint32_t> pass_sel_;    // pass mode: scratch for the threshold selection
  std::vector<uint32_t> histogram_;   // pass mode, parallel selection: per block, then summed
  std::vector<uint32_t> pass_cand_;   // pass mode: vertices under the pass threshold, in order
  std::vector<uint32_t> deferred_;    // pass mode: candidates the workers left, in order
  std::vector<uint32_t> touched_;     // pass mode: == pass_stamp_ once it kept a collapse of the
  uint32_t pass_stamp_ = 0;           //   pass, or in a strict pass once its cost or faces changed
  bool strict_ = false;               // this pass also skips the rings of its collapses (kStrictBelow)
  std::vector<uint32_t> live_list_;   // pass mode: live vertices, increasing (dead ones pruned)
  std::vector<uint64_t> heap_;        // 4-ary min-heap of queue_key(cost, vertex)
  std::vector<uint32_t> heap_pos_;    // index in heap_ of a queued vertex, kNone otherwise
  uint64_t live_vertices_ = 0, live_faces_ = 0;
  double cos2_turn_ = 0.25;           // squared cosine of the largest allowed normal turn
  double min_quality2_ = 0;           // (min_triangle_quality / (2 sqrt 3))^2, see check()
  bool greedy_ = false;

  // Parallel sweeps (pass mode, large meshes): the vertex ids are cut into kChunks ranges.
  bool parallel_ = false;
  std::vector<Ctx> workers_;          // one per chunk
  Ctx serial_;

  std::vector<uint32_t> remap_;
  std::vector<uint64_t> targets_;     // below the input's vertex count, descending
  std::size_t next_ = 0;              // first target not yet emitted
  SimplifyResult result_;
  double max_error_ = 0;
  IntersectionGuard guard_;
};

// ---------------------------------------------------------------------------------------------

void Simplifier::build_faces_and_positions() {
  nv_ = static_cast<uint32_t>(in_.vertex_count());
  nf_ = static_cast<uint32_t>(in_.face_count());
  const uint32_t* in_t = in_.triangles.data();
  fill_array(alive_, nv_, uint8_t(0));
  for (uint32_t f = 0; f < nf_; ++f) {
    const uint32_t* t = &in_t[3 * std::size_t(f)];
    assert(t[0] < nv_ && t[1] < nv_ && t[2] < nv_);
    if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) alive_[t[0]] = alive_[t[1]] = alive_[t[2]] = 1;
  }
  // Work in the canonical spatial numbering (spatial_order.hpp): vertex ranges are surface
  // patches whatever the file's order, and ties fall the same way for every copy of a scan.
  // The working -> input map is only needed here (4 bytes per vertex less for the whole run):
  // snapshots go the other way, through rank_.
  const std::vector<uint32_t> order = spatial_vertex_order(in_.positions.data(), nv_, alive_.data());
  rank_.resize(nv_);
  for (uint32_t i = 0; i < nv_; ++i) rank_[order[i]] = i;
  advise_huge_pages(T_.data(), in_.triangles.size() * sizeof(uint32_t));
  face_order_ = canonical_face_order(in_t, nf_, rank_, T_);
  X_.resize(in_.positions.size());
  for (uint32_t i = 0; i < nv_; ++i) {
    std::copy_n(&in_.positions[3 * std::size_t(order[i])], 3, &X_[3 * std::size_t(i)]);
    alive_[i] = 0;
  }
  fill_array(face_alive_, nf_, uint8_t(1));
  for (uint32_t f = 0; f < nf_; ++f) {
    const uint32_t* t = &T_[3 * std::size_t(f)];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      face_alive_[f] = 0;
      continue;
    }
    alive_[t[0]] = alive_[t[1]] = alive_[t[2]] = 1;
  }
  if (opt_.locked) {
    locked_.resize(nv_);
    for (uint32_t i = 0; i < nv_; ++i) locked_[i] = (*opt_.locked)[order[i]];
  }
  live_faces_ = std::count(face_alive_.begin(), face_alive_.end(), uint8_t(1));
  live_vertices_ = std::count(alive_.begin(), alive_.end(), uint8_t(1));

  // Normalise for conditioning: quadric entries grow with the 4th power of the coordinates, and a
  // scan sits far from the origin in millimetres; centring and scaling to a unit box keeps the
  // plane offsets d small, so Q(p) near 0 is not lost in cancellation.
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (uint32_t v = 0; v < nv_; ++v) {
    if (!alive_[v]) continue;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], X_[3 * std::size_t(v) + k]);
      hi[k] = std::max(hi[k], X_[3 * std::size_t(v) + k]);
    }
  }
  double centre[3] = {0, 0, 0}, extent = 0;
  if (live_vertices_ > 0) {
    for (int k = 0; k < 3; ++k) {
      centre[k] = 0.5 * (lo[k] + hi[k]);
      extent = std::max(extent, hi[k] - lo[k]);
    }
  }
  const double scale = extent > 0 ? 1.0 / extent : 1.0;
  for (int k = 0; k < 3; ++k) centre_[k] = centre[k];
  scale_ = scale;
}

// Slack per vertex slot: the kept vertex of a collapse usually gains two faces (valence
// 6 + 6 - 4 = 8 on a regular mesh), so two spare entries let most collapses stay in place.
constexpr uint32_t kSlotSlack = 2;

// Pass mode: the cheapest 1/4 of the live vertices are candidates in a pass. Measured on the
// 4M-face sample: 1/4 took 65 passes and 4.0 s to 100K vertices, 1/8 took 80 passes and 4.4 s,
// with the same max error (5.61e-14 vs 5.64e-14); 1/16 was slower still and no better.
constexpr uint64_t kPassFraction = 4;

// In every pass a vertex keeps at most one collapse, and strict passes also skip the ring of
// each collapse (vertices whose cost or whose target's faces it changed), as meshoptimizer's
// passes do. Costs are exact either way, but collapsing a ring vertex takes a collapse the next
// pass might rank behind others: with a few hundred candidates that cut of the cost order is
// coarse, and a subdivided cube lost a corner (a corner collapsed at cost 0.0016 while edge
// vertices had 0). In the large parallel passes the ring rule mostly costs time: 44 passes
// instead of 30, 1.88 s instead of 1.4 s from 4M faces to 100K vertices. So serial passes (small
// meshes, and the approach to each target) stay strict, and so do parallel ones below 4096
// candidates (the default smallest parallel pass). Without the one-collapse-per-kept-vertex
// rule as well (27 passes) a vertex could absorb a whole fan in one pass, and the 4M sample's
// 20K level measured 0.0708 % max error against 0.0448 % strict and 0.0485 % with it.
constexpr std::size_t kStrictBelow = 4096;
// Parallel rounds: a second round only for this many leftovers (below, the tasks cost more than
// they save); the first one from parallel_from_vertices / 16 candidates.
constexpr std::size_t kParallelCandidates = 256;
// A pass's selection runs in parallel blocks from this many live vertices.
constexpr std::size_t kParallelSelect = 1 << 16;
// Chunks of a parallel round: a fixed number, so the output does not depend on the machine;
// a few per core balance the load, and fewer cuts leave less to the next round.
constexpr uint32_t kChunks = 8;
// Fresh adjacency entries a worker keeps for relocated lists (a list is ~8 entries).
constexpr std::size_t kWorkerSlots = 2048;

void Simplifier::build_adjacency() {
  fill_array(adj_cnt_, nv_, 0u);
  for (uint32_t f = 0; f < nf_; ++f)
    if (face_alive_[f])
      for (int k = 0; k < 3; ++k) ++adj_cnt_[T_[3 * std::size_t(f) + k]];
  fill_array(adj_off_, nv_, 0u);
  fill_array(adj_cap_, nv_, 0u);
  std::size_t total = 0;
  for (uint32_t v = 0; v < nv_; ++v) {
    adj_off_[v] = static_cast<uint32_t>(total);
    adj_cap_[v] = adj_cnt_[v] ? adj_cnt_[v] + kSlotSlack : 0;
    total += adj_cap_[v];
  }
  if (total + total / 2 >= kNone) throw std::length_error("simplify_mesh: mesh too large for 32-bit adjacency");
  adj_used_ = total;
  // Relocated slots are appended. With the slack and the reuse of the removed vertex's slot
  // (place_list), relocations are rare: 14K entries over 1.9M collapses on the 4M-face sample, so
  // 1/64 extra is ample; running out only triggers a (linear) compaction.
  fill_array(adj_, total + total / 64 + 1024, 0u);
  std::fill(adj_cnt_.begin(), adj_cnt_.end(), 0u);
  for (uint32_t f = 0; f < nf_; ++f)
    if (face_alive_[f])
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = T_[3 * std::size_t(f) + k];
        adj_[adj_off_[v] + adj_cnt_[v]++] = f;
      }
}

void Simplifier::compact_arena(std::size_t extra) {
  std::size_t total = 0, live = 0;
  for (uint32_t v = 0; v < nv_; ++v) {
    total += adj_cnt_[v] ? adj_cnt_[v] + kSlotSlack : 0;
    live += adj_cnt_[v];
  }
  const std::size_t capacity = std::max(adj_.size(), total + total / 16 + extra + 1024);
  if (capacity >= kNone) throw std::length_error("simplify_mesh: adjacency arena exceeds 32 bits");
  // The live lists go out to a packed copy and back into the same arena at their new offsets:
  // by the time the arena fills up most vertices are gone, so the copy is a fraction of a second
  // arena, which would stay resident (about 70 MB on the 4.4M-face refinement). Only the slots'
  // used entries are ever read, so what stays beyond them makes no difference.
  std::vector<uint32_t> packed(live);
  std::size_t at = 0;
  for (uint32_t v = 0; v < nv_; ++v) {
    std::copy_n(&adj_[adj_off_[v]], adj_cnt_[v], &packed[at]);
    at += adj_cnt_[v];
  }
  if (adj_.size() < capacity) fill_array(adj_, capacity, 0u);
  std::size_t from = 0;
  at = 0;
  for (uint32_t v = 0; v < nv_; ++v) {
    const uint32_t n = adj_cnt_[v];
    std::copy_n(&packed[from], n, &adj_[at]);
    from += n;
    adj_off_[v] = static_cast<uint32_t>(at);
    adj_cap_[v] = n ? n + kSlotSlack : 0;
    at += adj_cap_[v];
  }
  adj_used_ = at;
  for (Ctx& w : workers_) w.arena_at = w.arena_end = 0;  // their blocks were in the old arena
}

// Stores v's new face list: in v's slot when it fits, else in the removed vertex u's slot (the
// merged list is about deg v + deg u - 4, so u's slot usually fits and stays nearby in memory),
// else in a fresh slot at the arena's end.
// A parallel worker takes fresh slots from its own block and returns false, changing nothing,
// when the block is used up (the collapse is then left to the serial part of the pass).
bool Simplifier::place_list(Ctx& c, uint32_t v, uint32_t u, const std::vector<uint32_t>& list) {
  const uint32_t n = static_cast<uint32_t>(list.size());
  if (n > adj_cap_[v] && n <= adj_cap_[u]) {
    adj_off_[v] = adj_off_[u];
    adj_cap_[v] = adj_cap_[u];
    adj_cap_[u] = 0;
  } else if (n > adj_cap_[v]) {
    if (c.chunk != kNone) {
      if (c.arena_at + n + kSlotSlack > c.arena_end) return false;
      adj_off_[v] = static_cast<uint32_t>(c.arena_at);
      adj_cap_[v] = n + kSlotSlack;
      c.arena_at += adj_cap_[v];
    } else {
      if (adj_used_ + n + kSlotSlack > adj_.size()) compact_arena(n + kSlotSlack);
      adj_off_[v] = static_cast<uint32_t>(adj_used_);
      adj_cap_[v] = n + kSlotSlack;
      adj_used_ += adj_cap_[v];
    }
  }
  std::copy(list.begin(), list.end(), &adj_[adj_off_[v]]);
  adj_cnt_[v] = n;
  return true;
}

void Simplifier::remove_face_from(uint32_t w, uint32_t f) {
  uint32_t* a = faces_of(w);
  const uint32_t n = adj_cnt_[w];
  // Keep the order (shift, not swap): a vertex's ring positions (the bits of rejected_) then
  // only move when its own faces change, which is exactly when rejected_ is reset.
  uint32_t i = 0;
  while (i < n && a[i] != f) ++i;
  assert(i < n);
  for (; i + 1 < n; ++i) a[i] = a[i + 1];
  adj_cnt_[w] = n - 1;
}

// Area-weighted face quadrics (Garland & Heckbert section 5: weighting by area makes the error
// independent of the tessellation density) plus, for every native boundary edge, a constraint
// plane through the edge and perpendicular to its face (section 6.2), so sliding a hole's
// outline costs error while sliding along it does not.
void Simplifier::build_quadrics_and_boundary() {
  fill_array(Q_, nv_, Quadric{});
  fill_array(area_, nv_, 0.0);
  fill_array(boundary_, nv_, uint8_t(0));
  std::vector<uint8_t> leaves(nv_, 0);  // has a boundary half-edge a -> b
  // Per vertex, in parallel: its faces' planes in face order (each face's plane is computed by
  // each of its corners, bit for bit the same value and the same sums as one pass over the
  // faces), and whether it has a boundary half-edge: the corner after it in a face that appears
  // in no other of its faces.
  parallel_parts(nv_, 1 << 14, [&](uint32_t begin, uint32_t end) {
    std::vector<uint32_t> next, prev;  // per face of a: the corners after and before it
    for (uint32_t a = begin; a != end; ++a) {
      const uint32_t n = adj_cnt_[a];
      if (!n) continue;
      const uint32_t* fa = faces_of(a);
      Quadric Q;
      double A = 0;
      next.resize(n);
      prev.resize(n);
      for (uint32_t i = 0; i < n; ++i) {
        const uint32_t* t = &T_[3 * std::size_t(fa[i])];
        const int k = t[0] == a ? 0 : (t[1] == a ? 1 : 2);
        next[i] = t[(k + 1) % 3];
        prev[i] = t[(k + 2) % 3];
        double nrm[3], sq;
        const V3 p0 = P(t[0]), p1 = P(t[1]), p2 = P(t[2]);
        triangle_shape(p0.x, p1.x, p2.x, nrm, sq);
        const double len = std::sqrt(dot3(nrm, nrm));
        if (len == 0) continue;
        const double nx = nrm[0] / len, ny = nrm[1] / len, nz = nrm[2] / len;
        const double d = -(nx * p0.x[0] + ny * p0.x[1] + nz * p0.x[2]);
        Quadric q;
        q.add_plane(nx, ny, nz, d, 0.5 * len);
        Q.add(q);
        A += 0.5 * len;
      }
      Q_[a] = Q;
      area_[a] = A;
      // a -> next[i] is a boundary half-edge when next[i] is in no other face of a (it is not
      // prev[i]: live faces have three distinct corners). In a closed fan every next corner is
      // some face's previous corner, found in a short search.
      for (uint32_t i = 0; i < n && !leaves[a]; ++i) {
        const uint32_t b = next[i];
        bool other = std::find(prev.begin(), prev.end(), b) != prev.end();
        for (uint32_t j = 0; j < n && !other; ++j) other = j != i && next[j] == b;
        leaves[a] = !other;
      }
    }
  });

  // The boundary edges, serially (they are few): constraint planes, loops.
  UnionFind loops(nv_);
  std::vector<std::pair<uint32_t, uint32_t>> boundary_edges;
  Ctx c;
  for (uint32_t a = 0; a < nv_; ++a) {
    if (!leaves[a]) continue;
    boundary_ring(c, a);
    const uint32_t n = adj_cnt_[a];
    const uint32_t* fa = faces_of(a);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t f = fa[i];
      const uint32_t* t = &T_[3 * std::size_t(f)];
      const int k = t[0] == a ? 0 : (t[1] == a ? 1 : 2);
      const uint32_t b = t[(k + 1) % 3];  // half-edge a -> b of face f
      if (c.ring_count[std::find(c.ring.begin(), c.ring.end(), b) - c.ring.begin()] != 1) continue;  // interior
      const V3 va = P(a), vb = P(b), vc = P(t[(k + 2) % 3]);
      const double* pa = va.x;
      const double* pb = vb.x;
      double fn[3], sq, e[3], m[3];
      triangle_shape(pa, pb, vc.x, fn, sq);
      sub3(pb, pa, e);
      cross3(e, fn, m);
      const double mlen = std::sqrt(dot3(m, m));
      if (mlen > 0) {
        const double mx = m[0] / mlen, my = m[1] / mlen, mz = m[2] / mlen;
        const double d = -(mx * pa[0] + my * pa[1] + mz * pa[2]);
        Quadric q;
        q.add_plane(mx, my, mz, d, opt_.boundary_weight * dot3(e, e));
        Q_[a].add(q);
        Q_[b].add(q);
      }
      boundary_[a] = boundary_[b] = 1;
      loops.unite(a, b);
      boundary_edges.emplace_back(a, b);
    }
  }
  // Loops numbered densely (by their union-find roots, in order): one edge count per loop rather
  // than an array over all vertices (4 bytes per vertex, 34 MB at 17M faces).
  fill_array(loop_, nv_, kNone);
  std::vector<uint32_t> roots;
  for (uint32_t v = 0; v < nv_; ++v)
    if (boundary_[v]) roots.push_back(loops.find(v));
  std::sort(roots.begin(), roots.end());
  roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
  for (uint32_t v = 0; v < nv_; ++v)
    if (boundary_[v])
      loop_[v] = static_cast<uint32_t>(std::lower_bound(roots.begin(), roots.end(), loops.find(v)) - roots.begin());
  loop_edges_.assign(roots.size(), 0u);
  for (const auto& [a, b] : boundary_edges) ++loop_edges_[loop_[a]];
}

void Simplifier::build_guard() {
  if (!opt_.watch || targets_.empty()) return;
  std::vector<uint8_t> watch(nf_);
  for (uint32_t f = 0; f < nf_; ++f) watch[f] = (*opt_.watch)[face_order_[f]];
  guard_.build(X_.data(), T_.data(), face_alive_.data(), nf_, watch.data());
  result_.guarded_faces = guard_.watched_faces();
}

// The cheapest allowed collapse a -> x over a's ring, skipping rejected ring positions. Static
// rules are applied here rather than as rejections: a locked vertex is never queued, and a
// boundary vertex only considers its two boundary edges (any other direction would pull the
// outline inwards or pinch two boundary stretches together).
bool Simplifier::best_collapse(Ctx& c, uint32_t a) {
  ++c.evaluations;
  if (!locked_.empty() && locked_[a]) {
    ++c.rejections.locked;
    return false;
  }
  const uint32_t* fa = faces_of(a);
  const uint32_t nfa = adj_cnt_[a];
  const uint64_t skip = rejected_[a];
  const Quadric& qa = Q_[a];
  const double scale = cost_scale(a);
  double best = INFINITY, best_static = INFINITY;
  uint32_t to = kNone;
  auto consider = [&](uint32_t x) {
    const double e = std::max(0.0, qa.eval(P(x).x)) * scale;  // == cost(a, x), bit for bit
    if (e < best || (e == best && x < to)) {  // lexicographic (cost, id): order-independent
      best = e;
      to = x;
    }
  };
  if (!boundary_[a]) {
    // Interior vertex: its faces form one closed, consistently oriented fan, so the corner after
    // a in each face visits every neighbour exactly once (ring position = face position). No
    // marks, no dedupe: this loop is the hot path of the whole simplifier.
    for (uint32_t i = 0; i < nfa; ++i) {
      if (i < 64 && ((skip >> i) & 1u)) continue;
      const uint32_t* t = &T_[3 * std::size_t(fa[i])];
      consider(t[0] == a ? t[1] : (t[1] == a ? t[2] : t[0]));
    }
  } else {
    boundary_ring(c, a);
    for (uint32_t i = 0, n = static_cast<uint32_t>(c.ring.size()); i < n; ++i) {
      if (i < 64 && ((skip >> i) & 1u)) continue;
      if (c.ring_count[i] != 1) {  // interior edge from a boundary vertex: a static rejection
        best_static = std::min(best_static, cost(a, c.ring[i]));
        continue;
      }
      consider(c.ring[i]);
    }
  }
  if (best_static < best) ++c.rejections.boundary;
  best_to_[a] = to;
  best_cost_[a] = best;
  return to != kNone;
}

// Boundary vertex: ring with multiplicity into c.ring / c.ring_count (a neighbour seen in one
// face is across a boundary edge), deduplicated by a linear search over the short ring.
void Simplifier::boundary_ring(Ctx& c, uint32_t a) {
  std::vector<uint32_t>& ring = c.ring;
  std::vector<uint32_t>& ring_count = c.ring_count;
  ring.clear();
  ring_count.clear();
  const uint32_t* fa = faces_of(a);
  for (uint32_t i = 0, nfa = adj_cnt_[a]; i < nfa; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fa[i])];
    for (int k = 0; k < 3; ++k) {
      const uint32_t x = t[k];
      if (x == a) continue;
      const auto it = std::find(ring.begin(), ring.end(), x);
      if (it == ring.end()) {
        ring.push_back(x);
        ring_count.push_back(1);
      } else {
        ++ring_count[it - ring.begin()];
      }
    }
  }
}

// The position of neighbour x in the enumeration of best_collapse (the bit of rejected_).
uint32_t Simplifier::ring_position(Ctx& c, uint32_t a, uint32_t x) {
  if (boundary_[a]) {
    boundary_ring(c, a);
    return static_cast<uint32_t>(std::find(c.ring.begin(), c.ring.end(), x) - c.ring.begin());
  }
  const uint32_t* fa = faces_of(a);
  for (uint32_t i = 0, nfa = adj_cnt_[a]; i < nfa; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fa[i])];
    if ((t[0] == a ? t[1] : (t[1] == a ? t[2] : t[0])) == x) return i;
  }
  return kNone;
}

void Simplifier::evaluate(Ctx& c, uint32_t a) {
  if (!alive_[a] || !best_collapse(c, a)) best_to_[a] = kNone;
  publish(a);
}

// Hands a's best collapse to the active queue: the heap, or the pass's cost table.
void Simplifier::publish(uint32_t a) {
  const bool none = best_to_[a] == kNone;
  if (greedy_) {
    if (none) heap_erase(a); else heap_set(a, queue_key(best_cost_[a], a));
  } else {
    pass_cost_[a] = none ? kNone : static_cast<uint32_t>(queue_key(best_cost_[a], a) >> 32);
  }
}

void Simplifier::sift_up(std::size_t i) {
  const uint64_t x = heap_[i];
  while (i > 0) {
    const std::size_t p = (i - 1) / 4;
    if (heap_[p] < x) break;
    heap_[i] = heap_[p];
    heap_pos_[uint32_t(heap_[i])] = static_cast<uint32_t>(i);
    i = p;
  }
  heap_[i] = x;
  heap_pos_[uint32_t(x)] = static_cast<uint32_t>(i);
}

// 4-ary: half the depth of a binary heap, and the 4 children (32 bytes) share a cache line.
void Simplifier::sift_down(std::size_t i) {
  const uint64_t x = heap_[i];
  const std::size_t n = heap_.size();
  for (;;) {
    const std::size_t c = 4 * i + 1;
    if (c >= n) break;
    std::size_t m = c;
    const std::size_t end = std::min(c + 4, n);
    for (std::size_t j = c + 1; j < end; ++j)
      if (heap_[j] < heap_[m]) m = j;
    if (x < heap_[m]) break;
    heap_[i] = heap_[m];
    heap_pos_[uint32_t(heap_[i])] = static_cast<uint32_t>(i);
    i = m;
  }
  heap_[i] = x;
  heap_pos_[uint32_t(x)] = static_cast<uint32_t>(i);
}

void Simplifier::heap_set(uint32_t v, uint64_t key) {
  uint32_t i = heap_pos_[v];
  if (i == kNone) {
    heap_.push_back(key);
    sift_up(heap_.size() - 1);
    return;
  }
  const uint64_t old = heap_[i];
  heap_[i] = key;
  if (key < old) sift_up(i); else sift_down(i);
}

void Simplifier::heap_erase(uint32_t v) {
  const uint32_t i = heap_pos_[v];
  if (i == kNone) return;
  heap_pos_[v] = kNone;
  const uint64_t last = heap_.back();
  heap_.pop_back();
  if (i == heap_.size()) return;
  heap_[i] = last;
  heap_pos_[uint32_t(last)] = i;
  sift_up(i);
  sift_down(heap_pos_[uint32_t(last)]);
}

// v's neighbours. An interior vertex's faces form one closed, consistently oriented fan, so the
// corner after v in each face is each neighbour once (the precondition of simplify_mesh: a clean
// manifold, kept so by the checks). A boundary vertex's are deduplicated by a linear search over
// the short ring rather than marks in a V-sized array: parallel workers share no scratch array,
// and it stays in L1.
void Simplifier::gather_ring(uint32_t v, std::vector<uint32_t>& ring) {
  ring.clear();
  const uint32_t* fv = faces_of(v);
  const uint32_t n = adj_cnt_[v];
  if (!boundary_[v]) {
    for (uint32_t i = 0; i < n; ++i) ring.push_back(next_corner(fv[i], v));
    return;
  }
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fv[i])];
    for (int k = 0; k < 3; ++k)
      if (t[k] != v && std::find(ring.begin(), ring.end(), t[k]) == ring.end()) ring.push_back(t[k]);
  }
}

// The checks of a collapse u -> v, cheapest first. Sets boundary_edge when {u, v} has one face.
Reject Simplifier::check(Ctx& c, uint32_t u, uint32_t v, bool& boundary_edge) {
  const uint32_t* fu = faces_of(u);
  const uint32_t nu = adj_cnt_[u];
  uint32_t shared = 0;
  uint32_t* opp = c.opp;
  opp[0] = opp[1] = kNone;
  for (uint32_t i = 0; i < nu; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fu[i])];
    if (t[0] == v || t[1] == v || t[2] == v) {
      if (shared < 2) opp[shared] = t[0] ^ t[1] ^ t[2] ^ u ^ v;
      ++shared;
    }
  }
  if (shared == 0 || shared > 2) return Reject::link;  // not an edge / non-manifold edge
  // A collapse removes the edge's faces from the opposite corners' lists (remove_face_from),
  // which nothing before has read: fetched now, they arrive while the checks run.
  for (uint32_t k = 0; k < shared; ++k) __builtin_prefetch(&adj_[adj_off_[opp[k]]]);
  boundary_edge = shared == 1;
  // A boundary vertex leaving along an interior edge would pull the outline inwards, or (when v
  // is a boundary vertex too) pinch the surface into a non-manifold vertex.
  if (boundary_[u] && !boundary_edge) return Reject::boundary;
  // Each boundary collapse removes one edge of its loop; a loop of 3 would close (or, for a lone
  // triangle, vanish).
  if (boundary_edge && loop_edges_[loop_[u]] <= 3) return Reject::boundary_loop;

  // Link condition (Dey et al. 1999; Hoppe 1993): the common neighbours of u and v must be
  // exactly the opposite corners of the edge's faces, otherwise the collapse glues two sheets.
  // Rings are short (about 6), so linear searches in two small lists beat marks in a V-sized
  // array: no random writes, everything stays in L1.
  // The rings come from gather_ring: an interior vertex's is one corner per face.
  const uint32_t* fv = faces_of(v);
  const uint32_t nvf = adj_cnt_[v];
  std::vector<uint32_t>& link_v = c.link_v;
  std::vector<uint32_t>& link_u = c.link_u;
  gather_ring(v, link_v);
  gather_ring(u, link_u);
  std::erase(link_u, v);
  uint32_t common = 0;
  for (const uint32_t x : link_u)
    if (std::find(link_v.begin(), link_v.end(), x) != link_v.end()) ++common;
  if (common != shared) return Reject::link;
  // Tetrahedron-like case: faces (u, w, x) and (v, w, x) both exist; the collapse would leave
  // (v, w, x) twice, back to back.
  if (shared == 2) {
    auto has_face = [&](const uint32_t* fl, uint32_t n, uint32_t w, uint32_t x) {
      for (uint32_t i = 0; i < n; ++i) {
        const uint32_t* t = &T_[3 * std::size_t(fl[i])];
        const bool hw = t[0] == w || t[1] == w || t[2] == w;
        const bool hx = t[0] == x || t[1] == x || t[2] == x;
        if (hw && hx) return true;
      }
      return false;
    };
    // A face of u with both w and x cannot contain v (w, x, v would make it (u, v, w) or
    // (u, v, x) with 4 corners), so has_face tests exactly (u, w, x) and (v, w, x).
    if (has_face(fu, nu, opp[0], opp[1]) && has_face(fv, nvf, opp[0], opp[1])) return Reject::link;
  }

  // Geometry of each face that moves (u replaced by v): no flip, no large turn, no new needle.
  const V3 vv = P(v);
  const double* pv = vv.x;
  double worst_before = INFINITY, worst_after = INFINITY;  // squared quality / 12 of the moved faces
  for (uint32_t i = 0; i < nu; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fu[i])];
    if (t[0] == v || t[1] == v || t[2] == v) continue;  // vanishes
    const V3 corner[3] = {P(t[0]), P(t[1]), P(t[2])};
    const double* p[3];
    const double* q[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = corner[k].x;
      q[k] = t[k] == u ? pv : p[k];
    }
    double n0[3], n1[3], sq0, sq1;
    triangle_shape(p[0], p[1], p[2], n0, sq0);
    triangle_shape(q[0], q[1], q[2], n1, sq1);
    // Squared forms (no sqrt on this path): with l = |n|,
    //   turn:    n0.n1 > cos(turn) l0 l1        <=>  d > 0 and d^2 > cos^2 l0^2 l1^2
    //   quality: 2 sqrt(3) l / sq, compared as l^2 / sq^2 against (min / (2 sqrt 3))^2
    const double l0 = dot3(n0, n0), l1 = dot3(n1, n1);
    if (l1 == 0) return Reject::needle;
    const double d = dot3(n0, n1);
    if (l0 > 0 && (d <= 0 || d * d < cos2_turn_ * l0 * l1)) return Reject::normal;
    worst_before = std::min(worst_before, sq0 > 0 ? l0 / (sq0 * sq0) : 0.0);
    worst_after = std::min(worst_after, l1 / (sq1 * sq1));
  }
  // Needles: the worst moved face may not end below the threshold and worse than the worst one
  // was. Judged per face instead ("no face ends worse"), a mesh made of needles (a UV sphere's
  // rings, stripe-scanner triangulations) could not move at all: almost every collapse worsens one
  // of its needles, and such a mesh stalled at 96 % of its vertices.
  if (worst_after < min_quality2_ && worst_after < worst_before) return Reject::needle;
  if (guarded(u)) {
    std::vector<uint32_t>& moved = c.scratch;
    moved.clear();
    for (uint32_t i = 0; i < nu; ++i) {
      const uint32_t* t = &T_[3 * std::size_t(fu[i])];
      if (t[0] != v && t[1] != v && t[2] != v) moved.push_back(fu[i]);
    }
    if (guard_.crosses(moved.data(), static_cast<uint32_t>(moved.size()), u, v, fu, nu)) return Reject::intersection;
  }
  return Reject::none;
}

// Returns false, changing nothing, when a parallel worker's block of fresh slots is used up.
bool Simplifier::collapse(Ctx& c, uint32_t u, uint32_t v, bool boundary_edge) {
  std::vector<uint32_t>& list = c.scratch;  // v's faces after the collapse
  list.clear();
  const uint32_t* fv = faces_of(v);
  for (uint32_t i = 0, n = adj_cnt_[v]; i < n; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fv[i])];
    if (t[0] != u && t[1] != u && t[2] != u) list.push_back(fv[i]);
  }
  const uint32_t* fu = faces_of(u);
  const uint32_t nu = adj_cnt_[u];
  for (uint32_t i = 0; i < nu; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fu[i])];
    if (t[0] != v && t[1] != v && t[2] != v) list.push_back(fu[i]);
  }
  // v's list is placed first: it may take u's slot, whose entries are still read below.
  std::vector<uint32_t>& old_u = c.ring3;
  old_u.assign(fu, fu + nu);
  const bool watched = guarded(u);  // before any corner changes: the guard's grid holds the old ones
  if (!place_list(c, v, u, list)) return false;
  if (watched) guard_.lift(old_u.data(), nu);
  for (const uint32_t f : old_u) {
    uint32_t* t = &T_[3 * std::size_t(f)];
    if (t[0] == v || t[1] == v || t[2] == v) {
      face_alive_[f] = 0;
      ++c.dead_faces;
      remove_face_from(t[0] ^ t[1] ^ t[2] ^ u ^ v, f);
    } else {
      for (int k = 0; k < 3; ++k)
        if (t[k] == u) t[k] = v;  // corner order, hence orientation, is kept
    }
  }
  adj_cnt_[u] = 0;
  Q_[v].add(Q_[u]);
  area_[v] += area_[u];
  alive_[u] = 0;
  ++c.dead_vertices;
  if (boundary_edge) --loop_edges_[loop_[v]];
  if (watched) {
    std::erase_if(old_u, [&](uint32_t f) { return !face_alive_[f]; });
    guard_.drop(old_u.data(), static_cast<uint32_t>(old_u.size()));
    guard_.maybe_rebuild();
  }
  return true;
}

// Re-evaluates every vertex whose best collapse may have changed: v (its quadric changed), each
// ring vertex (its faces changed, and its collapse onto v costs differently), and the neighbours of
// ring vertices that had a collapse onto that ring vertex rejected (its faces changed, so the
// rejection may no longer hold). Vertices further out keep valid entries: their quadrics, their
// faces and their neighbours' positions are untouched. A parallel worker leaves the last kind to
// the serial part of the pass when it lies in another chunk.
void Simplifier::after_collapse(Ctx& c, uint32_t u, uint32_t v) {
  std::vector<uint32_t>& ring2 = c.ring2;
  std::vector<uint32_t>& seen = c.seen;  // v, its ring and the vertices evaluated for rejections
  gather_ring(v, ring2);
  seen.assign(1, v);
  seen.insert(seen.end(), ring2.begin(), ring2.end());
  rejected_[v] = 0;
  was_target_[v] = 0;
  evaluate(c, v);
  if (!greedy_) touched_[v] = pass_stamp_;
  for (uint32_t w : ring2) {
    // A neighbour v already had: one that was not u's (not in link_u, u's ring without v, left by
    // the check that allowed this collapse) kept its faces; one of the edge's opposite corners
    // (opp) only lost u. Either way its other candidates, v included, cost the same, so unless
    // its best was u or it has a rejection to retry, it keeps its best (a boundary one is
    // re-evaluated for the rejection count). Bit-identical to evaluating it.
    const bool had_v =
        w == c.opp[0] || w == c.opp[1] || std::find(c.link_u.begin(), c.link_u.end(), w) == c.link_u.end();
    if (had_v && !boundary_[w] && rejected_[w] == 0 && best_to_[w] != u && best_to_[w] != kNone) {
      if (strict_) touched_[w] = pass_stamp_;
      continue;
    }
    // Exact shortcut for an interior ring vertex whose best target survives and that had no
    // rejection: a cost depends only on w's quadric and the target's position, so its other
    // candidates' costs are unchanged, it lost u and gained v (or kept it at the same cost), and
    // the new best is the old best or v. Its best may be v itself (not so while the cost added
    // Q_v(p_v), which the collapse changes). This saves the full ring evaluation for most ring
    // vertices and gives bit-identical results.
    const uint32_t old = best_to_[w];
    const bool shortcut = !boundary_[w] && rejected_[w] == 0 && old != kNone && old != u;
    rejected_[w] = 0;  // ring positions shifted: old rejections no longer address the same edges
    if (shortcut) {
      const double e = cost(w, v);
      if (e < best_cost_[w] || (e == best_cost_[w] && v < old)) {
        best_cost_[w] = e;
        best_to_[w] = v;
        publish(w);
      }
    } else {
      evaluate(c, w);
    }
    if (strict_) touched_[w] = pass_stamp_;
  }
  for (uint32_t w : ring2) {
    if (!was_target_[w]) continue;
    was_target_[w] = 0;
    gather_ring(w, c.ring3);
    for (uint32_t a : c.ring3) {
      if (!owns(c, a)) {
        c.reevaluate.push_back(a);
        continue;
      }
      if (!rejected_[a] || std::find(seen.begin(), seen.end(), a) != seen.end()) continue;
      seen.push_back(a);
      rejected_[a] = 0;
      evaluate(c, a);
    }
  }
}

// Whether x and all its neighbours are c's: then no other worker reads or writes them.
bool Simplifier::owns_ring(const Ctx& c, uint32_t x) {
  const uint32_t* fx = faces_of(x);
  if (!boundary_[x]) {  // x is c's (a candidate of c, or a neighbour of one already tested)
    for (uint32_t i = 0, n = adj_cnt_[x]; i < n; ++i)
      if (!owns(c, next_corner(fx[i], x))) return false;
    return true;
  }
  for (uint32_t i = 0, n = adj_cnt_[x]; i < n; ++i) {
    const uint32_t* t = &T_[3 * std::size_t(fx[i])];
    if (!owns(c, t[0]) || !owns(c, t[1]) || !owns(c, t[2])) return false;
  }
  return true;
}

void Simplifier::count(Ctx& c, Reject r) {
  SimplifyRejections& n = c.rejections;
  switch (r) {
    case Reject::boundary: ++n.boundary; break;
    case Reject::boundary_loop: ++n.boundary_loop; break;
    case Reject::link: ++n.link; break;
    case Reject::normal: ++n.normal; break;
    case Reject::needle: ++n.needle; break;
    case Reject::intersection: ++n.intersection; break;
    case Reject::none: break;
  }
}

// Adds a worker's counters to the run's and clears them.
void Simplifier::fold(Ctx& c) {
  result_.evaluations += c.evaluations;
  result_.collapses += c.collapses;
  add_rejections(result_.rejections, c.rejections);
  live_vertices_ -= c.dead_vertices;
  live_faces_ -= c.dead_faces;
  max_error_ = std::max(max_error_, c.max_error);
  c.evaluations = c.collapses = c.dead_vertices = c.dead_faces = 0;
  c.rejections = SimplifyRejections{};
}

// Mark, then compact: live vertices keep their input order, so the remap table is the provenance.
void Simplifier::snapshot(SimplifyLevel& level) {
  IndexedMesh& m = level.mesh;
  m.double_precision = in_.double_precision;
  // Vertices in the input's order (original_index increasing, so a level's vertices are a
  // subsequence of every finer level's), faces in the working order.
  remap_.resize(nv_);
  level.original_index.clear();
  level.original_index.reserve(live_vertices_);
  for (uint32_t o = 0; o < nv_; ++o) {
    const uint32_t v = rank_[o];
    if (!alive_[v]) continue;
    remap_[v] = static_cast<uint32_t>(level.original_index.size());
    level.original_index.push_back(o);
  }
  const std::size_t n = level.original_index.size();
  m.positions.resize(3 * n);
  if (in_.has_colors()) m.colors.resize(4 * n);
  if (!in_.quality.empty()) m.quality.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t o = level.original_index[i];
    std::copy_n(&in_.positions[3 * o], 3, &m.positions[3 * i]);
    if (in_.has_colors()) std::copy_n(&in_.colors[4 * o], 4, &m.colors[4 * i]);
    if (!in_.quality.empty()) m.quality[i] = in_.quality[o];
  }
  const PropertyBlock& va = in_.attributes;
  m.attributes = va.layout();
  if (!va.empty()) {
    m.attributes.bytes.resize(n * va.stride);
    for (std::size_t i = 0; i < n; ++i) std::copy_n(va.of(level.original_index[i]), va.stride, m.attributes.of(i));
  }
  const PropertyBlock& fa = in_.face_attributes;
  m.face_attributes = fa.layout();
  m.triangles.clear();
  m.triangles.reserve(3 * live_faces_);
  m.face_flags.clear();
  const bool flags = !in_.face_flags.empty();
  if (flags) m.face_flags.reserve(live_faces_);
  for (uint32_t f = 0; f < nf_; ++f) {
    if (!face_alive_[f]) continue;
    for (int k = 0; k < 3; ++k) m.triangles.push_back(remap_[T_[3 * std::size_t(f) + k]]);
    if (flags) m.face_flags.push_back(in_.face_flags[face_order_[f]]);
    if (!fa.empty()) {
      // A face keeps its values while its corners are its input corners; a face a collapse
      // re-pointed gets 0s.
      const uint32_t* t = &T_[3 * std::size_t(f)];
      const uint32_t* o = &in_.triangles[3 * std::size_t(face_order_[f])];
      bool same = true;
      for (int k = 0; k < 3; ++k) same &= t[k] == rank_[o[0]] || t[k] == rank_[o[1]] || t[k] == rank_[o[2]];
      const std::size_t at = m.face_attributes.bytes.size();
      m.face_attributes.bytes.resize(at + fa.stride, 0);
      if (same) std::copy_n(fa.of(face_order_[f]), fa.stride, &m.face_attributes.bytes[at]);
    }
  }
  if (opt_.recompute_normals) {
    add_normal_attributes(m);
    recompute_normals(m);
  }
  level.vertices = n;
  level.faces = m.face_count();
  level.max_error = max_error_;
  level.collapses = result_.collapses;
  level.rejections = result_.rejections;
  level.seconds = seconds_since(t0_);
}

// Cuts the vertex ids into kChunks ranges holding equal shares of `cand` (increasing ids), the
// cuts `shift` of a share later than at the share boundaries; works out which boundary loops lie
// in one chunk (a worker may collapse along those: it alone changes their edge counts).
void Simplifier::plan_chunks(const std::vector<uint32_t>& cand, double shift) {
  const std::size_t n = cand.size();
  for (uint32_t k = 0; k < kChunks; ++k) {
    Ctx& w = workers_[k];
    auto cut_at = [&](uint32_t j) -> uint32_t {
      if (j == 0) return 0;
      if (j == kChunks) return nv_;
      const auto i = static_cast<std::size_t>((j + shift) * double(n) / kChunks);
      return i < n ? cand[i] : nv_;
    };
    w.lo = cut_at(k);
    w.hi = std::max(w.lo, cut_at(k + 1));
  }
  constexpr uint32_t kUnset = kNone - 1;
  loop_chunk_.assign(loop_edges_.size(), kUnset);
  std::erase_if(boundary_list_, [&](uint32_t v) { return !alive_[v]; });
  uint32_t k = 0;
  for (uint32_t v : boundary_list_) {  // increasing, like the chunks
    while (v >= workers_[k].hi) ++k;
    uint32_t& lc = loop_chunk_[loop_[v]];
    lc = lc == kUnset || lc == k ? k : kNone;
  }
}

void Simplifier::init_queue_state() {
  fill_array(best_to_, nv_, kNone);
  fill_array(best_cost_, nv_, double(INFINITY));
  fill_array(rejected_, nv_, uint64_t(0));
  fill_array(was_target_, nv_, uint8_t(0));
}

void Simplifier::build_queue() {
  init_queue_state();
  fill_array(heap_pos_, nv_, kNone);
  heap_.clear();
  heap_.reserve(live_vertices_);
  for (uint32_t a = 0; a < nv_; ++a)
    if (alive_[a] && best_collapse(serial_, a)) heap_.push_back(queue_key(best_cost_[a], a));
  // Floyd's bottom-up heap construction, O(V).
  for (std::size_t i = 0; i < heap_.size(); ++i) heap_pos_[uint32_t(heap_[i])] = static_cast<uint32_t>(i);
  for (std::size_t i = heap_.size() / 4 + 1; i-- > 0;)
    if (i < heap_.size()) sift_down(i);
}

// Remembers that u -> v failed, so u's next evaluation offers its next-best direction, until u's
// ring changes (or v's, through was_target_).
void Simplifier::reject(Ctx& c, uint32_t u, uint32_t v, Reject r) {
  count(c, r);
  was_target_[v] = 1;
  const uint32_t pos = ring_position(c, u, v);
  if (pos < 64) {
    rejected_[u] |= uint64_t(1) << pos;
    evaluate(c, u);
  } else {
    rejected_[u] = ~uint64_t(0);  // no bit left for the rejection: wait for the ring to change
    best_to_[u] = kNone;
    publish(u);
  }
}

// One pass of the pass scheme (meshoptimizer-like): take the cost of the pass_size-th cheapest
// live vertex as the threshold, then sweep the candidates in index order and collapse each one
// whose current cost is still under the threshold. Both walk memory in order, which
// is what makes this several times faster than the heap on large meshes: the heap visits the
// mesh in cost order, i.e. at random, and pays a cache miss for nearly every access.
// Returns false when no vertex has an allowed collapse left.
bool Simplifier::run_pass(std::size_t pass_size) {
  ++result_.passes;
  uint32_t threshold = 0;
  if (!select_pass(pass_size, threshold)) return false;
  const uint64_t to_go = live_vertices_ - targets_[next_];
  // A parallel sweep cannot stop at a target, so it takes passes that cannot reach one.
  const bool in_parallel =
      parallel_ && pass_cand_.size() >= opt_.parallel_from_vertices / 16 && pass_cand_.size() <= to_go;
  ++pass_stamp_;  // clears touched_ for the new pass
  strict_ = !in_parallel || pass_cand_.size() < kStrictBelow;
  if (in_parallel) {
    parallel_sweep(threshold);
  } else {
    sweep(serial_, pass_cand_.data(), pass_cand_.size(), threshold);
  }
  fold(serial_);
  return true;
}

// Both sweeps walk the live vertices only (live_list_, pruned here): past 90% reduction a sweep
// over all input vertices would cost more than the collapses themselves. Costs are kept current
// by after_collapse, so a pass only gathers them, takes the pass_size-th cheapest as the
// threshold and lists the candidates under it, in vertex order. On large meshes the pruning and
// the gathering run on all cores in fixed blocks, giving the same lists.
bool Simplifier::select_pass(std::size_t pass_size, uint32_t& threshold) {
  const std::size_t n = live_list_.size();
  if (parallel_ && n >= kParallelSelect) {
    // The threshold by a radix select: a histogram of the costs' top 16 bits (float bits of a
    // positive cost order like the costs) finds the bucket of the k-th cheapest, whose few costs
    // are then ordered exactly.
    constexpr uint32_t B = 16, kBuckets = 1 << 16;
    std::array<std::size_t, B> kept{}, costs{}, start{}, under{};
    auto from = [&](uint32_t b) { return n * b / B; };
    auto blocks = [&](auto&& body) {
      parallel_parts(B, 1, [&](uint32_t begin, uint32_t end) {
        for (uint32_t b = begin; b != end; ++b) body(b);
      });
    };
    histogram_.resize(std::size_t(B + 1) * kBuckets);
    blocks([&](uint32_t b) {
      uint32_t* h = &histogram_[std::size_t(b) * kBuckets];
      std::fill(h, h + kBuckets, 0u);
      std::size_t out = from(b), c = 0;
      for (std::size_t i = from(b), end = from(b + 1); i < end; ++i) {
        const uint32_t a = live_list_[i];
        if (!alive_[a]) continue;
        live_list_[out++] = a;
        if (pass_cost_[a] == kNone) continue;
        ++c;
        ++h[pass_cost_[a] >> 16];
      }
      kept[b] = out - from(b);
      costs[b] = c;
    });
    std::size_t at = 0, total = 0;
    for (uint32_t b = 0; b < B; ++b) {
      std::memmove(&live_list_[at], &live_list_[from(b)], kept[b] * sizeof(uint32_t));
      start[b] = at;
      at += kept[b];
      total += costs[b];
    }
    live_list_.resize(at);
    if (total == 0) return false;
    uint32_t* sum = &histogram_[std::size_t(B) * kBuckets];
    parallel_parts(kBuckets, 4096, [&](uint32_t begin, uint32_t end) {
      for (uint32_t x = begin; x != end; ++x) {
        uint32_t c = 0;
        for (uint32_t b = 0; b < B; ++b) c += histogram_[std::size_t(b) * kBuckets + x];
        sum[x] = c;
      }
    });
    const std::size_t k = std::min(pass_size, total);
    std::size_t below = 0;
    uint32_t bucket = 0;
    while (below + sum[bucket] < k) below += sum[bucket++];
    std::array<std::vector<uint32_t>, B> in_bucket;
    blocks([&](uint32_t b) {
      for (std::size_t i = start[b], end = start[b] + kept[b]; i < end; ++i) {
        const uint32_t x = pass_cost_[live_list_[i]];
        if (x != kNone && (x >> 16) == bucket) in_bucket[b].push_back(x);
      }
    });
    pass_sel_.clear();
    for (const auto& v : in_bucket) pass_sel_.insert(pass_sel_.end(), v.begin(), v.end());
    const std::size_t kk = k - below;  // 1-based rank inside the bucket
    std::nth_element(pass_sel_.begin(), pass_sel_.begin() + (kk - 1), pass_sel_.end());
    threshold = pass_sel_[kk - 1];
    blocks([&](uint32_t b) {
      under[b] = static_cast<std::size_t>(std::count_if(&live_list_[start[b]], &live_list_[start[b]] + kept[b],
                                                        [&](uint32_t a) { return pass_cost_[a] <= threshold; }));
    });
    std::size_t cand = 0;
    for (uint32_t b = 0; b < B; ++b) {
      const std::size_t c = under[b];
      under[b] = cand;
      cand += c;
    }
    pass_cand_.resize(cand);
    blocks([&](uint32_t b) {
      std::size_t out = under[b];
      for (std::size_t i = start[b], end = start[b] + kept[b]; i < end; ++i)
        if (pass_cost_[live_list_[i]] <= threshold) pass_cand_[out++] = live_list_[i];
    });
    return true;
  }
  std::erase_if(live_list_, [&](uint32_t a) { return !alive_[a]; });
  pass_sel_.clear();
  for (uint32_t a : live_list_)
    if (pass_cost_[a] != kNone) pass_sel_.push_back(pass_cost_[a]);
  if (pass_sel_.empty()) return false;
  const std::size_t k = std::min(pass_size, pass_sel_.size());
  std::nth_element(pass_sel_.begin(), pass_sel_.begin() + (k - 1), pass_sel_.end());
  threshold = pass_sel_[k - 1];
  pass_cand_.clear();
  for (uint32_t a : live_list_)
    if (pass_cost_[a] <= threshold) pass_cand_.push_back(a);
  return true;
}

// Candidates are ~1 in 8 vertices, too sparse for the hardware prefetcher to follow their faces
// and corners; a software pipeline fetches the face lists 16 candidates ahead, the corners 8
// ahead and the corner positions 4 ahead (each stage reads what the previous one fetched).
// Prefetches have no effect on results. A worker only follows a candidate's best target into
// its own chunk (another chunk's vertex may be being written).
void Simplifier::sweep(Ctx& c, const uint32_t* cand, std::size_t nc, uint32_t threshold) {
  auto fetch_faces = [&](uint32_t a) {
    const uint32_t* f = faces_of(a);
    for (uint32_t i = 0, n = adj_cnt_[a]; i < n; ++i) __builtin_prefetch(&T_[3 * std::size_t(f[i])]);
  };
  auto fetch_corners = [&](uint32_t a) {
    const uint32_t* f = faces_of(a);
    for (uint32_t i = 0, n = adj_cnt_[a]; i < n; ++i)
      for (int j = 0; j < 3; ++j) __builtin_prefetch(X_.data() + 3 * std::size_t(T_[3 * std::size_t(f[i]) + j]));
  };
  auto fetch_quadric = [&](uint32_t a) {
    const char* q = reinterpret_cast<const char*>(&Q_[a]);
    __builtin_prefetch(q);
    __builtin_prefetch(q + sizeof(Quadric) - 1);
  };
  auto target = [&](uint32_t a) {
    const uint32_t b = best_to_[a];
    return b != kNone && owns(c, b) ? b : kNone;
  };
  for (std::size_t i = 0; i < nc; ++i) {
    if (c.chunk == kNone && next_ == targets_.size()) break;  // done (the work arrays are freed)
    if (i + 16 < nc) {
      const uint32_t a = cand[i + 16], b = target(a);
      __builtin_prefetch(&adj_[adj_off_[a]]);
      if (b != kNone) __builtin_prefetch(&adj_[adj_off_[b]]);
    }
    if (i + 8 < nc) {
      const uint32_t a = cand[i + 8], b = target(a);
      fetch_faces(a);
      if (b != kNone) fetch_faces(b);
    }
    if (i + 4 < nc) {
      const uint32_t a = cand[i + 4], b = target(a);
      fetch_corners(a);
      // What collapse() reads of u and v before anything else touches them: the quadrics (two
      // lines each) and the slot capacities.
      fetch_quadric(a);
      __builtin_prefetch(&adj_cap_[a]);
      if (b != kNone) {
        fetch_quadric(b);
        __builtin_prefetch(&adj_cap_[b]);
      }
    }
    sweep_one(c, cand[i], threshold);
  }
}

// The pass's step for candidate u. A parallel worker (c.chunk set) leaves to a later round what
// could reach another chunk: u or v with a neighbour outside the chunk, a boundary loop that
// crosses chunks, a list that needs a fresh slot when its block is used up.
void Simplifier::sweep_one(Ctx& c, uint32_t u, uint32_t threshold) {
  if (pass_cost_[u] > threshold || touched_[u] == pass_stamp_ || !alive_[u]) return;
  const bool worker = c.chunk != kNone;
  if (worker && !owns_ring(c, u)) {
    c.deferred.push_back(u);
    return;
  }
  // The guard's grid is shared: a collapse that moves a watched face waits for the serial part.
  if (worker && guarded(u)) {
    c.deferred.push_back(u);
    return;
  }
  const uint32_t v = best_to_[u];
  if (touched_[v] == pass_stamp_) return;
  if (worker && (!owns_ring(c, v) || (boundary_[u] && loop_chunk_[loop_[u]] != c.chunk))) {
    c.deferred.push_back(u);
    return;
  }
  bool boundary_edge = false;
  const Reject r = check(c, u, v, boundary_edge);
  if (r != Reject::none) {
    reject(c, u, v, r);
    return;
  }
  const double e = best_cost_[u];  // == cost(u, v): kept exact
  if (!collapse(c, u, v, boundary_edge)) {
    c.deferred.push_back(u);
    return;
  }
  c.max_error = std::max(c.max_error, e);
  pass_cost_[u] = kNone;
  ++c.collapses;
  after_collapse(c, u, v);
  if (!worker) emit_reached();
}

// The pass's candidates chunk by chunk in parallel, then what the workers left in a second
// parallel round with the cuts moved by half a chunk (what was next to a cut is now inside a
// chunk), then the rest serially in vertex order. A worker only collapses u -> v when u, v and
// all their neighbours are its chunk's: every vertex it writes (u, v, their rings, the faces of
// u) is its own, and every vertex it reads is its own or a neighbour of one, whose faces no
// other worker can change (they have a corner outside that worker's chunk). A collapse inside a
// chunk never makes a vertex adjacent to another chunk, so those tests hold through a round. The
// outcome depends on the candidates only, never on the threads or their timing: the same
// output on any machine.
void Simplifier::parallel_sweep(uint32_t threshold) {
  // Fresh slots are rare (~1 in 130 collapses on the 4M-face sample), so each worker keeps a
  // small block of the arena across passes and gets a new one when little is left; the blocks
  // depend on the chunks' own use only, which keeps the arena deterministic.
  auto low = [](const Ctx& w) { return w.arena_end - w.arena_at < kWorkerSlots / 4; };
  const auto refills = static_cast<std::size_t>(std::count_if(workers_.begin(), workers_.end(), low));
  if (adj_used_ + refills * kWorkerSlots > adj_.size()) compact_arena(kChunks * kWorkerSlots);  // all refill
  for (Ctx& w : workers_)
    if (low(w)) {
      w.arena_at = adj_used_;
      adj_used_ += kWorkerSlots;
      w.arena_end = adj_used_;
    }
  // Both rounds cut by the pass's candidates, the second half a share later: its cuts fall in
  // the middle of the first round's chunks, far from the first round's leftovers.
  const std::vector<uint32_t>* cand = &pass_cand_;
  std::vector<uint32_t>* left = &deferred_;
  for (const double shift : {0.0, 0.5}) {
    plan_chunks(pass_cand_, shift);
    std::vector<std::size_t> first(kChunks + 1, cand->size());
    for (uint32_t k = 0; k < kChunks; ++k)
      first[k] = std::lower_bound(cand->begin(), cand->end(), workers_[k].lo) - cand->begin();
    parallel_parts(kChunks, 1, [&](uint32_t begin, uint32_t end) {
      for (uint32_t k = begin; k != end; ++k)
        sweep(workers_[k], cand->data() + first[k], first[k + 1] - first[k], threshold);
    });
    for (Ctx& w : workers_) fold(w);
    for (Ctx& w : workers_) {
      for (uint32_t a : w.reevaluate) {
        if (!rejected_[a]) continue;
        rejected_[a] = 0;
        evaluate(serial_, a);
      }
      w.reevaluate.clear();
    }
    left->clear();
    for (Ctx& w : workers_) {  // increasing: chunk by chunk, each in order
      left->insert(left->end(), w.deferred.begin(), w.deferred.end());
      w.deferred.clear();
    }
    cand = left;
    left = &pass_sel_;  // free once the threshold is known
    if (cand->size() < std::min<uint64_t>(kParallelCandidates, opt_.parallel_from_vertices / 16)) break;
  }
  ++result_.parallel_passes;
  result_.serial_leftovers += cand->size();
  sweep(serial_, cand->data(), cand->size(), threshold);
}

// Before the last snapshot: what only the collapses need (about 200 bytes per input vertex) is
// freed, so the last level reuses that memory instead of adding to the peak. Nothing reads it
// after the last target: the sweeps stop there.
void Simplifier::release_work() {
  auto drop = [](auto& a) { std::remove_reference_t<decltype(a)>().swap(a); };
  drop(Q_); drop(area_); drop(adj_); drop(adj_off_); drop(adj_cnt_); drop(adj_cap_);
  drop(best_to_); drop(best_cost_); drop(rejected_); drop(was_target_); drop(pass_cost_); drop(pass_sel_);
  drop(histogram_); drop(pass_cand_); drop(deferred_); drop(touched_); drop(live_list_); drop(heap_);
  drop(heap_pos_); drop(X_); drop(locked_);
  guard_ = IntersectionGuard{};
}

void Simplifier::emit_reached() {
  fold(serial_);
  while (next_ < targets_.size() && live_vertices_ <= targets_[next_]) {
    SimplifyLevel level;
    level.target = targets_[next_++];
    level.reached = true;
    if (next_ == targets_.size()) release_work();
    snapshot(level);
    result_.levels.push_back(std::move(level));
  }
}

// Out of valid collapses: the remaining targets get the final state, marked not reached.
void Simplifier::emit_final() {
  fold(serial_);
  while (next_ < targets_.size()) {
    SimplifyLevel level;
    level.target = targets_[next_++];
    level.reached = false;
    if (next_ == targets_.size()) release_work();
    snapshot(level);
    result_.levels.push_back(std::move(level));
  }
}

SimplifyResult Simplifier::run() {
  assert(!opt_.locked || opt_.locked->size() == in_.vertex_count());
  assert(!opt_.watch || opt_.watch->size() == in_.face_count());
  if (in_.vertex_count() >= kNone || in_.face_count() >= kNone / 3)
    throw std::length_error("simplify_mesh: more than 2^32 vertices or corners");
  // Flips are always rejected, so turns beyond 90 degrees act as 90.
  const double cos_turn = std::max(0.0, std::cos(opt_.max_normal_turn_degrees * std::numbers::pi / 180.0));
  cos2_turn_ = cos_turn * cos_turn;
  min_quality2_ = opt_.min_triangle_quality * opt_.min_triangle_quality / 12.0;
  greedy_ = opt_.order == SimplifyOrder::greedy;

  for (uint64_t t : opt_.targets)
    if (t < in_.vertex_count()) targets_.push_back(t);
  std::sort(targets_.begin(), targets_.end(), std::greater<>());
  targets_.erase(std::unique(targets_.begin(), targets_.end()), targets_.end());
  if (targets_.empty()) {
    result_.seconds = seconds_since(t0_);
    return std::move(result_);
  }

  build_faces_and_positions();
  build_adjacency();
  build_quadrics_and_boundary();
  build_guard();
  if (in_.face_flags.empty() && in_.face_attributes.empty()) std::vector<uint32_t>().swap(face_order_);  // only snapshots' flags need it

  emit_reached();
  if (next_ == targets_.size()) {  // every target at or above the referenced vertices
    result_.seconds = seconds_since(t0_);
    return std::move(result_);
  }
  if (opt_.order == SimplifyOrder::greedy) {
    build_queue();
    result_.setup_seconds = seconds_since(t0_);
    while (next_ < targets_.size() && !heap_.empty()) {
      const uint32_t u = uint32_t(heap_[0]), v = best_to_[u];
      bool boundary_edge = false;
      const Reject r = check(serial_, u, v, boundary_edge);
      if (r != Reject::none) {
        reject(serial_, u, v, r);
        continue;
      }
      serial_.max_error = std::max(serial_.max_error, best_cost_[u]);  // == cost(u, v): kept exact
      heap_erase(u);
      collapse(serial_, u, v, boundary_edge);
      ++serial_.collapses;
      after_collapse(serial_, u, v);
      emit_reached();
    }
  } else {
    init_queue_state();
    fill_array(pass_cost_, nv_, kNone);
    fill_array(touched_, nv_, 0u);
    live_list_.clear();
    live_list_.reserve(live_vertices_);
    for (uint32_t a = 0; a < nv_; ++a)
      if (alive_[a]) live_list_.push_back(a);
    parallel_ = nv_ >= opt_.parallel_from_vertices;
    workers_.assign(kChunks, Ctx{});
    for (uint32_t k = 0; k < kChunks; ++k) workers_[k].chunk = k;
    for (uint32_t v = 0; v < nv_; ++v)
      if (boundary_[v] && alive_[v]) boundary_list_.push_back(v);
    // Evaluations only write the evaluated vertex's entries: any split is safe.
    plan_chunks(live_list_, 0.0);
    parallel_parts(kChunks, 1, [&](uint32_t begin, uint32_t end) {
      for (uint32_t k = begin; k != end; ++k)
        for (uint32_t a = workers_[k].lo; a < workers_[k].hi; ++a)
          if (alive_[a]) evaluate(workers_[k], a);
    });
    for (Ctx& w : workers_) fold(w);
    result_.setup_seconds = seconds_since(t0_);
    std::size_t idle = 0;
    while (next_ < targets_.size()) {
      // Pass size: the cheapest 1/kPassFraction of the live vertices are candidates (a collapse
      // touches ~8 vertices, so fewer actually collapse), never more than the distance to the
      // next target, so the last collapses before a snapshot are still the cheapest ones.
      const uint64_t to_go = live_vertices_ - targets_[next_];
      uint64_t k = std::max<uint64_t>(1, std::min<uint64_t>(to_go, live_vertices_ / kPassFraction));
      k = std::min<uint64_t>(k << std::min<std::size_t>(idle, 24), nv_);  // all rejected: widen
      const uint64_t before = result_.collapses, rejected_before = result_.rejections.total();
      const bool any_candidate = run_pass(static_cast<std::size_t>(k));
      if (!any_candidate) break;
      if (result_.collapses == before) {
        if (result_.rejections.total() == rejected_before) break;
        ++idle;
      } else {
        idle = 0;
      }
    }
  }
  emit_final();
  result_.seconds = seconds_since(t0_);
  return std::move(result_);
}

}  // namespace

SimplifyResult simplify_mesh(const IndexedMesh& mesh, const SimplifyOptions& options) {
  Simplifier s(mesh, options);
  return s.run();
}

}  // namespace gravifix
