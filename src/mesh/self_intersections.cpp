// Self-intersection search: a float BVH proposes candidate face pairs, exact predicates decide.
//
// Broad phase: Embree's BVH-vs-BVH collision query (rtcCollide, Embree 3) on a user geometry
// (RTC_GEOMETRY_TYPE_USER with a bounds callback) covering all usable faces, collided with
// itself. A face's box is its double box (relative to the mesh's centre, see face_box) rounded
// outward to float, plus one more float step on each side: the float box contains the exact box, so the float BVH can only propose too many
// pairs, never too few, and faces that merely touch (a vertex resting on a face) stay
// overlapping however Embree compares boxes internally. To keep Embree's per-primitive cost
// down, each primitive is a small cluster of consecutive faces (see form_clusters).
// Narrow phase: faces_intersect_improperly_nondegenerate, built only on exact orient2d /
// orient3d signs (Shewchuk 1997 filters with an exact expansion fallback), so no intersection is
// missed or invented by rounding.
//
// The candidate pairs (SelfIntersectionResult::candidate_pairs) are the unordered pairs of
// usable faces whose float boxes overlap. They come in two kinds, handled differently for cost
// only:
//  - faces sharing a vertex index (about three quarters of all candidates on a typical surface;
//    their boxes always overlap): enumerated from the vertex -> face incidence lists, each pair
//    once, at its smallest shared vertex. The BVH's reports of such pairs are dropped.
//  - all other pairs: from the BVH. Embree's collider reports every pair of primitives (here
//    clusters) whose leaves overlap; when a scene is collided with itself a pair may come as
//    (i, j), as (j, i) or both, and a cluster is never paired with itself. The callback expands
//    cluster pairs into face pairs, the pairs inside each cluster are added separately, and all
//    are normalised to (min, max) and deduplicated by sorting them
//    before the exact test.
// Storing only the second kind keeps the transient memory near 35 bytes per face instead of
// ~130. Every stage splits its work into fixed chunks and the found pairs are sorted at the end,
// so the result depends neither on the thread count nor on the order of Embree's reports.
#include "self_intersections.hpp"

#include <embree3/rtcore.h>
#ifdef __SSE__
#include <immintrin.h>
#endif
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <numbers>
#include <stdexcept>
#include <string>

#include "edge_map.hpp"
#include "embree_device.hpp"
#include "exact_predicates.hpp"
#include "parallel_bucket.hpp"
#include "spatial_order.hpp"
#include "vertex_extent.hpp"
#include "triangle_intersection.hpp"

// Build with -DGRAVIFIX_SI_TIMING to print the wall time of each stage to stderr.
#ifdef GRAVIFIX_SI_TIMING
#include <chrono>
#include <cstdio>
#define SI_TICK(name)                                                                         \
  do {                                                                                        \
    const auto now_ = std::chrono::steady_clock::now();                                       \
    std::fprintf(stderr, "  %-12s %.3f s\n", name,                                            \
                 std::chrono::duration<double>(now_ - tick_).count());                        \
    tick_ = now_;                                                                             \
  } while (0)
#else
#define SI_TICK(name) (void)0
#endif

namespace gravifix {
namespace {

using FacePair = std::pair<uint32_t, uint32_t>;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kFloatMax = std::numeric_limits<float>::max();

// The neighbouring floats of a finite float, by stepping its bit pattern (std::nextafter is a
// library call, and the bounds are computed for every face).
inline float next_up(float f) {
  if (f == 0.0f) return std::numeric_limits<float>::denorm_min();
  const auto bits = std::bit_cast<uint32_t>(f);
  return std::bit_cast<float>(f > 0.0f ? bits + 1 : bits - 1);
}
inline float next_down(float f) { return -next_up(-f); }

// The largest float <= x, then one more step down for the touching margin. Values beyond the
// float range clamp to the largest float or to infinity, which is still conservative.
inline float round_down(double x) {
  if (x > kFloatMax) return std::numeric_limits<float>::max();
  if (x <= -kFloatMax) return -kInf;
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x) f = next_down(f);
  return next_down(f);
}

// The smallest float >= x, then one more step up.
inline float round_up(double x) {
  if (x < -kFloatMax) return -std::numeric_limits<float>::max();
  if (x >= kFloatMax) return kInf;
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = next_up(f);
  return next_up(f);
}

inline const double* vertex(const double* pos, uint32_t v) { return pos + 3 * std::size_t{v}; }

inline bool share_an_index(const uint32_t* a, const uint32_t* b) {
  return a[0] == b[0] || a[0] == b[1] || a[0] == b[2] || a[1] == b[0] || a[1] == b[1] ||
         a[1] == b[2] || a[2] == b[0] || a[2] == b[1] || a[2] == b[2];
}

struct FloatBox {
  float lo[3];
  float hi[3];
};

// The face's double box, relative to `centre` and scaled by `scale` (a power of two), rounded
// outward to float (see the file comment). Relative to the mesh's centre because a float has 24
// bits: a scan in georeferenced coordinates (UTM, a site grid: millions of units from the origin)
// would get boxes a float step wide there, 0.25 units at 4e6, every face's box overlapping all
// its neighbours' for metres, and the candidate pairs would grow with the square of the face
// count. Scaled so the mesh spans about one unit because Embree's traversal squares and sums
// float extents: at 1e19 they overflow and pairs were lost. The subtraction's double rounding is
// far below a float step; one more step outward covers it; the scaling is exact.
//
// Boxes are clamped into [-kBoxClamp, kBoxClamp] (the scan itself spans about one unit there):
// clamping both ends is monotone, so boxes that overlapped still do (boxes wholly beyond the
// clamp may overlap where they did not: more candidates, decided exactly), and Embree's squared
// extents stay finite whatever the far vertices' coordinates.
constexpr float kBoxClamp = 0x1p60f;
inline float clamp_box(float x) { return std::clamp(x, -kBoxClamp, kBoxClamp); }
inline FloatBox face_box(const double* pos, const uint32_t* t, const double* centre, double scale) {
  const double* a = vertex(pos, t[0]);
  const double* b = vertex(pos, t[1]);
  const double* c = vertex(pos, t[2]);
  FloatBox box;
  for (int k = 0; k < 3; ++k) {
    box.lo[k] = clamp_box(next_down(round_down((std::min({a[k], b[k], c[k]}) - centre[k]) * scale)));
    box.hi[k] = clamp_box(next_up(round_up((std::max({a[k], b[k], c[k]}) - centre[k]) * scale)));
  }
  return box;
}

inline void grow(FloatBox& into, const FloatBox& b) {
  for (int k = 0; k < 3; ++k) {
    into.lo[k] = std::min(into.lo[k], b.lo[k]);
    into.hi[k] = std::max(into.hi[k], b.hi[k]);
  }
}

inline float extent(const FloatBox& b) {
  return std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
}

// The BVH's primitives are small clusters of consecutive usable faces, not single faces: Embree's
// build costs about 0.3 us per primitive and its traversal a few ns per reported pair, both of
// which dominated the whole search with one face per primitive. Consecutive faces of a scan are
// nearly always neighbours, but nothing relies on it: a face joins the current cluster only if
// the cluster's box stays compact, so an incoherent face order just yields single-face clusters.
// Any grouping is correct, because a cluster box contains its faces' boxes.
constexpr std::size_t kClusterMax = 4;
constexpr float kClusterSpread = 2.0f;  // cluster extent <= spread * largest member extent

// Arrays that are overwritten completely right after allocation: no zero-fill (at 4M faces the
// fill of these three was a tenth of the search).
template <class T>
using Uninitialised = std::vector<T, UninitialisedAllocator<T>>;

// A cluster's member boxes side by side (one float lane per member), so one entry's box is tested
// against all of them in a few vector instructions. Lanes past the cluster's size hold an empty
// box (lo = +inf, hi = -inf), which overlaps nothing.
struct alignas(16) MemberBoxes {
  float lo[3][kClusterMax];
  float hi[3][kClusterMax];
};

struct Clusters {
  std::vector<uint32_t> face;        // usable faces in index order ("entries")
  Uninitialised<FloatBox> box;       // per entry, until the clusters are formed
  Uninitialised<uint32_t> begin;     // cluster c holds entries [begin[c], begin[c + 1])
  Uninitialised<MemberBoxes> members;  // per cluster
  std::size_t count() const { return begin.size() - 1; }
};

// Frees the entry boxes, then fills `members` with the same boxes computed again (cheaper than
// holding both arrays at once: they are the search's largest).
template <class BoxOf>
void form_members(Clusters& c, BoxOf&& box_of) {
  Uninitialised<FloatBox>().swap(c.box);
  const std::size_t n = c.count();
  c.members.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      MemberBoxes& m = c.members[k];
      for (std::size_t s = 0; s < kClusterMax; ++s) {
        const std::size_t i = c.begin[k] + s;
        const FloatBox b = i < c.begin[k + 1] ? box_of(i) : FloatBox{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}};
        for (int a = 0; a < 3; ++a) m.lo[a][s] = b.lo[a], m.hi[a][s] = b.hi[a];
      }
    }
  });
}

// Bit s set when member s of `m` overlaps the box (lo, hi).
inline uint32_t member_hits(const MemberBoxes& m, const float lo[3], const float hi[3]) {
  static_assert(kClusterMax == 4, "one SSE register per coordinate");
#ifdef __SSE__
  __m128 ok = _mm_and_ps(_mm_cmple_ps(_mm_load_ps(m.lo[0]), _mm_set1_ps(hi[0])),
                         _mm_cmple_ps(_mm_set1_ps(lo[0]), _mm_load_ps(m.hi[0])));
  for (int a = 1; a < 3; ++a)
    ok = _mm_and_ps(ok, _mm_and_ps(_mm_cmple_ps(_mm_load_ps(m.lo[a]), _mm_set1_ps(hi[a])),
                                   _mm_cmple_ps(_mm_set1_ps(lo[a]), _mm_load_ps(m.hi[a]))));
  return static_cast<uint32_t>(_mm_movemask_ps(ok));
#else
  uint32_t hits = 0;
  for (std::size_t s = 0; s < kClusterMax; ++s)
    hits |= uint32_t((m.lo[0][s] <= hi[0]) & (lo[0] <= m.hi[0][s]) & (m.lo[1][s] <= hi[1]) &
                     (lo[1] <= m.hi[1][s]) & (m.lo[2][s] <= hi[2]) & (lo[2] <= m.hi[2][s]))
            << s;
  return hits;
#endif
}

// Clusters never span a fixed chunk of entries, so chunks are formed in parallel and the result
// does not depend on the thread count: one pass counts each chunk's clusters, the second writes
// them in place (the arrays are large, and a copy would touch their memory twice).
void form_clusters(Clusters& c) {
  const std::size_t n = c.face.size();
  constexpr std::size_t kChunk = std::size_t(1) << 16;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  // Calls emit(first entry, box) for each cluster of chunk k, in order; returns their number.
  auto chunk_clusters = [&](std::size_t k, auto&& emit) {
    const std::size_t i0 = k * kChunk, i1 = std::min(n, i0 + kChunk);
    std::size_t count = 0, first = i0, size = 1;
    FloatBox current = c.box[i0];
    float largest = extent(c.box[i0]);
    for (std::size_t i = i0 + 1; i < i1; ++i) {
      FloatBox joined = current;
      grow(joined, c.box[i]);
      const float member = std::max(largest, extent(c.box[i]));
      if (size < kClusterMax && extent(joined) <= kClusterSpread * member) {
        current = joined;
        largest = member;
        ++size;
        continue;
      }
      emit(count++, first, current);
      first = i;
      current = c.box[i];
      largest = extent(c.box[i]);
      size = 1;
    }
    emit(count++, first, current);
    return count;
  };
  std::vector<std::size_t> start(chunks + 1, 0);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
    start[k + 1] = chunk_clusters(k, [](std::size_t, std::size_t, const FloatBox&) {});
  });
  for (std::size_t k = 0; k < chunks; ++k) start[k + 1] += start[k];
  c.begin.resize(start[chunks] + 1);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t k) {
    chunk_clusters(k, [&](std::size_t i, std::size_t first, const FloatBox&) {
      c.begin[start[k] + i] = static_cast<uint32_t>(first);
    });
  });
  c.begin[start[chunks]] = static_cast<uint32_t>(n);
}

// Pairs found by the broad phase, kept per thread in fixed-size blocks so growing never copies.
struct PairBlocks {
  static constexpr std::size_t kBlock = std::size_t{1} << 16;
  std::vector<std::vector<uint64_t>> blocks;  // (min face << 32) | max face
  /// True when the key filled a block.
  bool push(uint64_t key) {
    if (blocks.empty() || blocks.back().size() == kBlock) {
      blocks.emplace_back();
      blocks.back().reserve(kBlock);
    }
    blocks.back().push_back(key);
    return blocks.back().size() == kBlock;
  }
};

std::atomic<uint64_t> query_generation{0};

struct CollideContext {
  const uint32_t* tris;
  const Clusters* clusters;   // the first scene's
  const Clusters* clusters1;  // the second scene's: the same when the scene is collided with itself
  uint64_t generation;  // unique per query, keys the per-thread cache below
  tbb::enumerable_thread_specific<PairBlocks> pairs;
  // The cap on stored keys (0: none). Embree reports a pair of clusters once or twice, so a key
  // is stored at most twice: past 2 * cap stored keys the distinct candidates are past the cap
  // too, and the search stops storing. Counted by full blocks, so a thread touches the shared
  // counter once per kBlock keys.
  uint64_t key_limit = 0;
  std::atomic<uint64_t> keys_in_full_blocks{0};
  std::atomic<bool> over{false};

  bool stopped() const { return over.load(std::memory_order_relaxed); }
  void count_full_block() {
    const uint64_t n = keys_in_full_blocks.fetch_add(PairBlocks::kBlock, std::memory_order_relaxed) + PairBlocks::kBlock;
    if (key_limit && n > key_limit) over.store(true, std::memory_order_relaxed);
  }
};

// enumerable_thread_specific::local() is a hash lookup and Embree calls the collision callback
// for every few pairs, so the current thread's buffer is cached, keyed by the query generation.
struct ThreadCache {
  uint64_t generation = 0;
  PairBlocks* blocks = nullptr;
};
thread_local ThreadCache thread_cache;

PairBlocks& local_blocks(CollideContext& ctx) {
  if (thread_cache.generation != ctx.generation) {
    thread_cache.blocks = &ctx.pairs.local();
    thread_cache.generation = ctx.generation;
  }
  return *thread_cache.blocks;
}

// Candidates between the members of clusters c0 and c1 (or, with c0 == c1, the pairs of members
// s < t of one cluster): boxes overlap and no shared vertex (those pairs come from the incidence
// lists). The box tests go without branches: their outcomes are unpredictable, and
// mispredictions were most of this function's time.
// With two scenes (c0 of the first, c1 of the second) every pair of members is a candidate: a
// face in both is paired with itself, which shares its indices and is dropped like a neighbour.
void expand(CollideContext& ctx, PairBlocks& out, std::size_t c0, std::size_t c1) {
  if (ctx.stopped()) return;
  const Clusters& c = *ctx.clusters;
  const Clusters& d = *ctx.clusters1;
  const bool same = &c == &d && c0 == c1;
  const MemberBoxes& a = c.members[c0];
  const MemberBoxes& b = d.members[c1];
  const std::size_t i0 = c.begin[c0], n0 = c.begin[c0 + 1] - i0, j0 = d.begin[c1];
  for (std::size_t s = 0; s < n0; ++s) {
    const float lo[3] = {a.lo[0][s], a.lo[1][s], a.lo[2][s]};
    const float hi[3] = {a.hi[0][s], a.hi[1][s], a.hi[2][s]};
    uint32_t hits = member_hits(b, lo, hi);
    if (same) hits &= ~((2u << s) - 1);  // members after s only
    if (!hits) continue;
    const uint64_t f = c.face[i0 + s];
    const uint32_t* tf = ctx.tris + 3 * f;
    for (; hits; hits &= hits - 1) {
      const uint64_t g = d.face[j0 + std::countr_zero(hits)];
      if (share_an_index(tf, ctx.tris + 3 * g)) continue;
      if (out.push(f < g ? (f << 32 | g) : (g << 32 | f))) ctx.count_full_block();
    }
  }
}

void bounds_callback(const RTCBoundsFunctionArguments* args) {
  const auto* clusters = static_cast<const Clusters*>(args->geometryUserPtr);
  const MemberBoxes& m = clusters->members[args->primID];
  float lo[3], hi[3];  // the union of the members (empty lanes do not count)
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::min(std::min(m.lo[a][0], m.lo[a][1]), std::min(m.lo[a][2], m.lo[a][3]));
    hi[a] = std::max(std::max(m.hi[a][0], m.hi[a][1]), std::max(m.hi[a][2], m.hi[a][3]));
  }
  RTCBounds* out = args->bounds_o;
  out->lower_x = lo[0];
  out->lower_y = lo[1];
  out->lower_z = lo[2];
  out->upper_x = hi[0];
  out->upper_y = hi[1];
  out->upper_z = hi[2];
}

// Called by Embree, possibly from several threads at once, with pairs of clusters whose boxes
// may overlap. A cluster paired with itself is never reported (Embree drops equal primIDs when
// a scene is collided with itself); those pairs are expanded separately. Two scenes report every
// pair, equal primIDs included (they are different clusters).
void collide_callback(void* user, RTCCollision* collisions, unsigned int count) {
  auto* ctx = static_cast<CollideContext*>(user);
  PairBlocks& out = local_blocks(*ctx);
  const bool self = ctx->clusters == ctx->clusters1;
  for (unsigned int k = 0; k < count; ++k) {
    const unsigned int c0 = collisions[k].primID0;
    const unsigned int c1 = collisions[k].primID1;
    if (self && c0 == c1) continue;
    expand(*ctx, out, c0, c1);
  }
}

[[noreturn]] void embree_failure(RTCDevice device, const char* what) {
  const RTCError code = device ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
  throw std::runtime_error(std::string("embree: ") + what + " failed (error " +
                           std::to_string(static_cast<int>(code)) + ")");
}

// Owns an Embree scene for the duration of one query (the device is the process's).
struct EmbreeScene {
  RTCScene scene = nullptr;
  EmbreeScene() = default;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;
  ~EmbreeScene() {
    if (scene) rtcReleaseScene(scene);
  }
};

// A scene of one user geometry: the clusters' boxes.
void build_scene(RTCDevice device, const Clusters& clusters, EmbreeScene& out) {
  out.scene = rtcNewScene(device);
  if (!out.scene) embree_failure(device, "rtcNewScene");
  // The low-quality (Morton) build is about twice as fast to build and, with its larger
  // leaves, also faster to collide than the SAH build: the BVH is used once.
  rtcSetSceneBuildQuality(out.scene, RTC_BUILD_QUALITY_LOW);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  if (!geometry) embree_failure(device, "rtcNewGeometry");
  rtcSetGeometryUserPrimitiveCount(geometry, static_cast<unsigned int>(clusters.count()));
  rtcSetGeometryUserData(geometry, const_cast<Clusters*>(&clusters));
  rtcSetGeometryBoundsFunction(geometry, bounds_callback, const_cast<Clusters*>(&clusters));
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(out.scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(out.scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) embree_failure(device, "building the BVH");
}

// The first scene (ctx.clusters) collided with the second (ctx.clusters1, or itself).
void collide(CollideContext& ctx) {
  const RTCDevice device = shared_embree_device();
  EmbreeScene first, second;
  build_scene(device, *ctx.clusters, first);
  if (ctx.clusters1 != ctx.clusters) build_scene(device, *ctx.clusters1, second);
#ifdef GRAVIFIX_SI_TIMING
  auto tick_ = std::chrono::steady_clock::now();
#endif
  rtcCollide(first.scene, second.scene ? second.scene : first.scene, collide_callback, &ctx);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) embree_failure(device, "rtcCollide");
  SI_TICK("(traversal)");
}

// True when no two of the faces around v (`first`..`last`, the usable faces at v) can meet
// other than in v or in an edge they share, proved without testing pairs: the faces form one
// consistently oriented fan (closed, or open with a total angle under 2 pi), and its projection
// on a coordinate plane is one-to-one, i.e. every face projects with the same exact orientation
// (orient2d, exact) and the wedges at v wind around it once. Then two faces at v can only share
// points whose projections lie on the projection of their common vertex or edge, and a
// non-degenerate projection is one-to-one on each face, so those points are the common vertex or
// edge themselves. On a scan almost every vertex passes, and the pairs around it need no exact
// test. False (test every pair) whenever the structure is anything else.
bool fan_projects_one_to_one(const double* pos, const uint32_t* tris, uint32_t v, const uint32_t* first,
                             const uint32_t* last) {
  constexpr std::size_t kMaxFan = 32;
  const std::size_t n = static_cast<std::size_t>(last - first);
  if (n < 2) return true;
  if (n > kMaxFan) return false;
  uint32_t a[kMaxFan], b[kMaxFan];  // face i is (v, a[i], b[i]) in its own winding
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t* t = tris + 3 * std::size_t{first[i]};
    const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
    a[i] = t[(k + 1) % 3];
    b[i] = t[(k + 2) % 3];
  }
  // Fan order: each face's b is the next face's a. An open fan starts at the face whose a is no
  // face's b; a closed one anywhere. Any other structure (two fans, a repeated edge) fails.
  std::size_t start = 0;
  bool open = false;
  for (std::size_t i = 0; i < n && !open; ++i) {
    bool is_b = false;
    for (std::size_t j = 0; j < n; ++j) is_b |= b[j] == a[i];
    if (!is_b) start = i, open = true;
  }
  bool used[kMaxFan] = {};
  std::size_t cur = start, last_face = start;
  for (std::size_t step = 0; step < n; ++step) {
    if (used[cur]) return false;
    used[cur] = true;
    last_face = cur;
    if (step + 1 == n) break;
    std::size_t next = n;
    for (std::size_t j = 0; j < n; ++j)
      if (a[j] == b[cur]) {
        if (next != n) return false;  // the edge (v, b) has more than two faces
        next = j;
      }
    if (next == n) return false;
    cur = next;
  }
  if (!open && b[last_face] != a[start]) return false;
  // Projection axis: the largest component of the summed normals (any axis is correct; this
  // one makes the orientations most likely to agree).
  const double* pv = vertex(pos, v);
  double nsum[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    const double* pa = vertex(pos, a[i]);
    const double* pb = vertex(pos, b[i]);
    const double e[3] = {pa[0] - pv[0], pa[1] - pv[1], pa[2] - pv[2]};
    const double f[3] = {pb[0] - pv[0], pb[1] - pv[1], pb[2] - pv[2]};
    nsum[0] += e[1] * f[2] - e[2] * f[1];
    nsum[1] += e[2] * f[0] - e[0] * f[2];
    nsum[2] += e[0] * f[1] - e[1] * f[0];
  }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(nsum[k]) > std::abs(nsum[axis])) axis = k;
  if (nsum[axis] == 0) return false;
  const int sign = nsum[axis] > 0 ? 1 : -1;
  const int x = (axis + 1) % 3, y = (axis + 2) % 3;  // (x, y, axis) is right-handed
  const double v2[2] = {pv[x], pv[y]};
  for (std::size_t i = 0; i < n; ++i) {
    const double* pa = vertex(pos, a[i]);
    const double* pb = vertex(pos, b[i]);
    const double a2[2] = {pa[x], pa[y]}, b2[2] = {pb[x], pb[y]};
    if (exact::orient2d(v2, a2, b2) != sign) return false;
  }
  // Every wedge now turns the same way by less than pi, exactly. Closed fan: it winds once iff
  // exactly one wedge crosses the reference ray from v (direction +x, or -x when the fan turns
  // clockwise), i.e. goes from the half-plane below it into the half-plane above it, with the
  // ray itself counted above. Exact: comparisons of coordinates only.
  // A clockwise fan is mirrored (y negated) to turn counter-clockwise.
  auto above = [&](uint32_t w) {
    const double* p = vertex(pos, w);
    return p[y] != v2[1] ? sign * (p[y] - v2[1]) > 0 : p[x] > v2[0];
  };
  if (!open) {
    std::size_t crossings = 0;
    for (std::size_t i = 0; i < n; ++i) crossings += !above(a[i]) && above(b[i]);
    return crossings == 1;
  }
  // Open fan (a boundary vertex): the wedges must add up to less than a full turn. The wedge
  // angles are each in (0, pi) exactly; rounding can only misplace one near 0 or pi, which is
  // clamped, so the sum is within far less than the margin of the true total.
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double* pa = vertex(pos, a[i]);
    const double* pb = vertex(pos, b[i]);
    const double ex = pa[x] - v2[0], ey = pa[y] - v2[1], fx = pb[x] - v2[0], fy = pb[y] - v2[1];
    const double cross = sign * (ex * fy - ey * fx), dot = ex * fx + ey * fy;
    total += cross > 0 ? std::atan2(cross, dot) : (dot < 0 ? std::numbers::pi : 0.0);
  }
  return total < 2 * std::numbers::pi - 1e-3;
}

// Results of one fixed chunk of work.
struct ChunkResult {
  std::vector<FacePair> pairs;
  uint64_t candidates = 0;
};

}  // namespace

namespace {

// Faces that can take part, in increasing order: indices in range, three distinct corners, finite
// coordinates, not collinear. The others are never reported, so they stay out of the BVH and the
// incidence lists.
std::vector<uint32_t> usable_faces(const IndexedMesh& mesh) {
  const std::size_t face_count = mesh.face_count();
  const std::size_t vertex_count = mesh.vertex_count();
  const uint32_t* tris = mesh.triangles.data();
  const double* pos = mesh.positions.data();
  std::vector<uint8_t> usable(face_count, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, face_count, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t f = r.begin(); f != r.end(); ++f) {
                        const uint32_t* t = tris + 3 * f;
                        if (t[0] >= vertex_count || t[1] >= vertex_count || t[2] >= vertex_count)
                          continue;
                        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
                        const double* a = vertex(pos, t[0]);
                        const double* b = vertex(pos, t[1]);
                        const double* c = vertex(pos, t[2]);
                        bool finite = true;  // NaN or infinite coordinates: no geometry to test
                        for (int k = 0; k < 3; ++k)
                          finite = finite && std::isfinite(a[k]) && std::isfinite(b[k]) &&
                                   std::isfinite(c[k]);
                        usable[f] = finite && !exact::collinear3d(a, b, c);
                      }
                    });
  std::vector<uint32_t> prim_face;
  prim_face.reserve(face_count);
  for (std::size_t f = 0; f < face_count; ++f)
    if (usable[f]) prim_face.push_back(static_cast<uint32_t>(f));
  return prim_face;
}

// The usable faces' boxes, grouped into the BVH's clusters; `also`, when given, gets its faces'
// clusters in the same frame (one robust box, so boxes of the two compare).
void build_clusters(const IndexedMesh& mesh, Clusters& clusters, Clusters* also = nullptr) {
  const uint32_t* tris = mesh.triangles.data();
  const double* pos = mesh.positions.data();
  // Centre and extent of the robust box of the vertices (vertex_extent.hpp), not of the bounding
  // box: a few vertices decoded as 1e38 would scale the scan itself below a float step, every
  // face's box would then be the same, and the candidates all pairs (a 4.6K-face file with 16
  // such vertices: 4.4 s). Faces out there get boxes clamped to kBoxClamp (see face_box).
  const VertexExtent robust = measure_vertex_extent(mesh);
  double centre[3], extent = 0;
  for (int k = 0; k < 3; ++k) {
    centre[k] = 0.5 * robust.q1[k] + 0.5 * robust.q3[k];
    extent = std::max(extent, robust.q3[k] - robust.q1[k]);
  }
  // 2^-e with 2^e >= the extent: exact in double, and overlaps are invariant under it.
  const double scale = extent > 0 && std::isfinite(extent) ? std::ldexp(1.0, -std::ilogb(extent) - 1) : 1.0;
  for (Clusters* c : {&clusters, also}) {
    if (!c) continue;
    const std::vector<uint32_t>& prim_face = c->face;
    c->box.resize(prim_face.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, prim_face.size(), 4096),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i)
                          c->box[i] = face_box(pos, tris + 3 * std::size_t{prim_face[i]}, centre, scale);
                      });
    form_clusters(*c);
    form_members(*c, [&](std::size_t i) { return face_box(pos, tris + 3 * std::size_t{prim_face[i]}, centre, scale); });
  }
}

// Pairs sharing a vertex: per vertex, its usable faces (each list in increasing face order) two
// by two, each pair visited once, at its smallest shared vertex; none at a vertex whose fan
// projects one-to-one (fan_projects_one_to_one). `prim_face` (the usable faces) is released once
// the lists are built. Nothing, when the pairs at shared corners alone pass `candidate_cap`.
// With `open`, only pairs with an open face, at the open faces' corners (every shared vertex of
// such a pair is one): only those vertices get their lists.
std::optional<std::vector<ChunkResult>> pairs_sharing_a_vertex(const IndexedMesh& mesh, std::vector<uint32_t> prim_face,
                                                               uint64_t candidate_cap, const std::vector<uint8_t>* open) {
  const std::size_t vertex_count = mesh.vertex_count();
  const uint32_t* tris = mesh.triangles.data();
  const double* pos = mesh.positions.data();
  std::vector<uint8_t> listed;  // with `open`: the vertices whose lists are built
  if (open) {
    listed.assign(vertex_count, 0);
    for (uint32_t f : prim_face)
      if ((*open)[f])
        for (int k = 0; k < 3; ++k) listed[tris[3 * std::size_t{f} + k]] = 1;
  }
  Uninitialised<uint32_t> incident;
  const std::vector<uint64_t> incidence_offsets =
      parallel_bucket<uint64_t>(prim_face.size(), vertex_count, incident, [&](std::size_t i, auto&& emit) {
        const uint32_t f = prim_face[i];
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = tris[3 * std::size_t{f} + k];
          if (!open || listed[v]) emit(v, f);
        }
      });
  std::vector<uint32_t>().swap(prim_face);
  if (candidate_cap) {
    // A pair of faces shares at most 3 corners, so it is counted at most 3 times here: past
    // 3 * cap the pairs sharing a corner are past the cap, and are not visited.
    uint64_t at_corners = 0;
    for (std::size_t v = 0; v < vertex_count; ++v) {
      const uint64_t d = incidence_offsets[v + 1] - incidence_offsets[v];
      at_corners += d * (d - 1) / 2;
    }
    if (at_corners > 3 * candidate_cap) return std::nullopt;
  }
  constexpr std::size_t kVertexChunk = 4096;
  std::vector<ChunkResult> vertex_chunks((vertex_count + kVertexChunk - 1) / kVertexChunk);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, vertex_chunks.size(), 1),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t c = r.begin(); c != r.end(); ++c) {
          ChunkResult& out = vertex_chunks[c];
          const std::size_t end = std::min(vertex_count, (c + 1) * kVertexChunk);
          for (std::size_t v = c * kVertexChunk; v < end; ++v) {
            const uint32_t* first = incident.data() + incidence_offsets[v];
            const uint32_t* last = incident.data() + incidence_offsets[v + 1];
            if (open && std::none_of(first, last, [&](uint32_t f) { return (*open)[f] != 0; })) continue;
            const bool proper = fan_projects_one_to_one(pos, tris, static_cast<uint32_t>(v), first, last);
            for (const uint32_t* i = first; i != last; ++i) {
              const uint32_t* a = tris + 3 * std::size_t{*i};
              for (const uint32_t* j = i + 1; j != last; ++j) {
                if (open && !(*open)[*i] && !(*open)[*j]) continue;
                const uint32_t* b = tris + 3 * std::size_t{*j};
                // Visit the pair once, at its smallest shared vertex.
                uint32_t smallest = std::numeric_limits<uint32_t>::max();
                for (int x = 0; x < 3; ++x)
                  if (a[x] < smallest && (a[x] == b[0] || a[x] == b[1] || a[x] == b[2]))
                    smallest = a[x];
                if (smallest != v) continue;
                ++out.candidates;
                if (!proper && faces_intersect_improperly_nondegenerate(pos, a, b)) out.pairs.emplace_back(*i, *j);
              }
            }
          }
        }
      });
  return vertex_chunks;
}

// Pairs without a shared vertex: the BVH's reports, sorted and deduplicated. They are few (a
// quarter of all candidates); arrays indexed by face to bucket them cost more, at first touch,
// than sorting the keys. The reports are released as they are gathered.
Uninitialised<uint64_t> separate_keys(CollideContext& ctx) {
  std::size_t reported = 0;
  for (const PairBlocks& local : ctx.pairs)
    for (const std::vector<uint64_t>& block : local.blocks) reported += block.size();
  Uninitialised<uint64_t> keys(reported);
  {
    std::size_t at = 0;
    for (PairBlocks& local : ctx.pairs)
      for (std::vector<uint64_t>& block : local.blocks) {
        std::copy(block.begin(), block.end(), keys.begin() + at);
        at += block.size();
        std::vector<uint64_t>().swap(block);
      }
  }
  tbb::parallel_sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

// The pairs of `keys` (min face << 32 | max face) that intersect, decided exactly.
std::vector<ChunkResult> separate_pairs(const IndexedMesh& mesh, const Uninitialised<uint64_t>& keys) {
  const uint32_t* tris = mesh.triangles.data();
  const double* pos = mesh.positions.data();
  constexpr std::size_t kPairChunk = 8192;
  std::vector<ChunkResult> face_chunks((keys.size() + kPairChunk - 1) / kPairChunk);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, face_chunks.size(), 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t c = r.begin(); c != r.end(); ++c) {
                        ChunkResult& out = face_chunks[c];
                        const std::size_t end = std::min(keys.size(), (c + 1) * kPairChunk);
                        out.candidates = end - c * kPairChunk;
                        for (std::size_t i = c * kPairChunk; i < end; ++i) {
                          const uint32_t lo = static_cast<uint32_t>(keys[i] >> 32), hi = static_cast<uint32_t>(keys[i]);
                          if (faces_intersect_improperly_nondegenerate(pos, tris + 3 * std::size_t{lo}, tris + 3 * std::size_t{hi}))
                            out.pairs.emplace_back(lo, hi);
                        }
                      }
                    });
  return face_chunks;
}

// Every chunk's pairs, sorted, and their candidates counted.
void gather_pairs(const std::vector<ChunkResult>& vertex_chunks, const std::vector<ChunkResult>& face_chunks,
                  SelfIntersectionResult& result) {
  std::size_t total = 0;
  for (const auto* chunks : {&vertex_chunks, &face_chunks})
    for (const ChunkResult& chunk : *chunks) {
      total += chunk.pairs.size();
      result.candidate_pairs += chunk.candidates;
    }
  result.pairs.reserve(total);
  for (const auto* chunks : {&vertex_chunks, &face_chunks})
    for (const ChunkResult& chunk : *chunks)
      result.pairs.insert(result.pairs.end(), chunk.pairs.begin(), chunk.pairs.end());
  std::sort(result.pairs.begin(), result.pairs.end());
}

// `open`: null, or a flag per face; then only pairs with an open face are searched.
SelfIntersectionResult find_in_order(const IndexedMesh& mesh, uint64_t candidate_cap, const std::vector<uint8_t>* open) {
  SelfIntersectionResult result;
  const uint32_t* tris = mesh.triangles.data();
  if (mesh.face_count() < 2) return result;
  if (mesh.face_count() > std::numeric_limits<uint32_t>::max())
    throw std::length_error("find_self_intersections: more than 2^32-1 faces");
#ifdef GRAVIFIX_SI_TIMING
  auto tick_ = std::chrono::steady_clock::now();
#endif
  Clusters clusters, open_clusters;
  clusters.face = usable_faces(mesh);
  SI_TICK("usable flags");
  if (clusters.face.size() < 2) return result;
  if (open) {
    for (uint32_t f : clusters.face)
      if ((*open)[f]) open_clusters.face.push_back(f);
    if (open_clusters.face.empty()) return result;
  }
  build_clusters(mesh, clusters, open ? &open_clusters : nullptr);
  SI_TICK("clusters");

  // Broad phase: candidate pairs without a shared vertex, from the BVH's cluster pairs and from
  // the pairs inside each cluster; with `open`, the open faces' scene collided with every face's
  // (a pair inside one cluster of the second is then a pair of two clusters).
  CollideContext ctx{tris, open ? &open_clusters : &clusters, &clusters, ++query_generation, {}};
  ctx.key_limit = 2 * candidate_cap;
  collide(ctx);
  SI_TICK("rtcCollide");
  const std::size_t cluster_count = clusters.count();
  if (!open)
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cluster_count, 4096),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        PairBlocks& out = ctx.pairs.local();
                        for (std::size_t c = r.begin(); c != r.end(); ++c) expand(ctx, out, c, c);
                      });
  for (Clusters* c : {&clusters, &open_clusters}) {
    Uninitialised<MemberBoxes>().swap(c->members);
    Uninitialised<uint32_t>().swap(c->begin);
  }
  std::vector<uint32_t>().swap(open_clusters.face);
  SI_TICK("collide");
  // Past the cap, nothing is decided (see the header): the result says only that.
  auto stop = [&] {
    SelfIntersectionResult over;
    over.complete = false;
    over.candidate_pairs = candidate_cap + 1;
    return over;
  };
  if (ctx.stopped()) return stop();
  const Uninitialised<uint64_t> keys = separate_keys(ctx);
  if (candidate_cap && keys.size() > candidate_cap) return stop();

  const std::optional<std::vector<ChunkResult>> vertex_chunks =
      pairs_sharing_a_vertex(mesh, std::move(clusters.face), candidate_cap, open);
  if (!vertex_chunks) return stop();
  SI_TICK("adjacent");
  if (candidate_cap) {
    uint64_t adjacent = 0;
    for (const ChunkResult& chunk : *vertex_chunks) adjacent += chunk.candidates;
    if (adjacent + keys.size() > candidate_cap) return stop();
  }
  const std::vector<ChunkResult> face_chunks = separate_pairs(mesh, keys);
  SI_TICK("separate");
  gather_pairs(*vertex_chunks, face_chunks, result);
  return result;
}

}  // namespace

// The BVH's clusters group consecutive faces and the incidence lists walk consecutive vertices:
// in a numbering that jumps about (a shuffled file) they hold far-apart faces, and a 4.4M-face
// shuffled scan took 4.4x the time and 2.7x the memory. Such a mesh is searched in canonical
// order and the pairs mapped back (the pairs are the same; only their numbering differs).
namespace {

SelfIntersectionResult find_any_order(const IndexedMesh& mesh, uint64_t candidate_cap, const std::vector<uint8_t>* open) {
  if (numbering_is_local(mesh)) return find_in_order(mesh, candidate_cap, open);
  IndexedMesh canonical;
  const CanonicalMesh c = canonical_order(mesh, canonical);
  std::vector<uint8_t> canonical_open;
  if (open) {
    canonical_open.resize(c.face_order.size());
    for (std::size_t i = 0; i < canonical_open.size(); ++i) canonical_open[i] = (*open)[c.face_order[i]];
  }
  SelfIntersectionResult r = find_in_order(canonical, candidate_cap, open ? &canonical_open : nullptr);
  for (auto& pair : r.pairs) pair = std::minmax(c.face_order[pair.first], c.face_order[pair.second]);
  std::sort(r.pairs.begin(), r.pairs.end());
  return r;
}

}  // namespace

SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh, uint64_t candidate_cap) {
  return find_any_order(mesh, candidate_cap, nullptr);
}

SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh) { return find_self_intersections(mesh, 0); }

SelfIntersectionResult find_self_intersections_touching(const IndexedMesh& mesh, const std::vector<uint8_t>& open) {
  if (open.size() != mesh.face_count()) throw std::invalid_argument("find_self_intersections_touching: one flag per face");
  return find_any_order(mesh, 0, &open);
}

uint64_t intersection_candidate_cap(uint64_t faces) { return (uint64_t{1} << 21) + 64 * faces; }

}  // namespace gravifix
