// Self-intersection search: a float BVH proposes candidate face pairs, exact predicates decide.
//
// Broad phase: Embree's BVH-vs-BVH collision query (rtcCollide, Embree 3) on a user geometry of
// all usable faces, collided with itself. Each primitive's box is the face's double box rounded
// outward to float, plus one more float step on each side: the float box contains the exact
// box, so the float BVH can only propose too many pairs, never too few, and faces that merely
// touch (a vertex resting on a face) stay overlapping however Embree compares boxes internally.
// Narrow phase: faces_intersect_improperly_nondegenerate, built only on exact orient2d /
// orient3d signs (Shewchuk 1997 filters with an exact expansion fallback), so no intersection is
// missed or invented by rounding.
//
// The candidate pairs are the unordered pairs of usable faces whose closed double boxes overlap.
// They split in two kinds, handled differently because of cost, not of meaning:
//  - faces sharing a vertex index (about three quarters of all candidates on a typical surface,
//    and always overlapping): enumerated from the vertex -> face incidence, each pair once at
//    its smallest shared vertex; the BVH reports of such pairs are dropped in the callback.
//  - all other pairs: taken from the BVH reports. Embree's collider reports, for every pair of
//    overlapping leaves, all primitive pairs of the two leaves, and when a scene is collided
//    with itself a pair may come as (i, j), as (j, i) or both. The callback keeps those whose
//    double boxes overlap, normalised to (min, max); they are deduplicated by a bucket sort on
//    the smaller face index before the exact test.
// Not storing the adjacent pairs keeps the transient memory at ~35 bytes per face instead of
// ~130, which matters on multi-million-face scans. Every stage splits its work into fixed
// chunks of faces or vertices and the found pairs are sorted at the end, so the result does not
// depend on the thread count or on the order in which Embree delivers its reports.
#include "self_intersections.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "exact_predicates.hpp"
#include "triangle_intersection.hpp"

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

// Closed double boxes of two faces overlap.
inline bool face_boxes_overlap(const double* pos, const uint32_t* a, const uint32_t* b) {
  const double* a0 = vertex(pos, a[0]);
  const double* a1 = vertex(pos, a[1]);
  const double* a2 = vertex(pos, a[2]);
  const double* b0 = vertex(pos, b[0]);
  const double* b1 = vertex(pos, b[1]);
  const double* b2 = vertex(pos, b[2]);
  for (int k = 0; k < 3; ++k) {
    const double alo = std::min({a0[k], a1[k], a2[k]}), ahi = std::max({a0[k], a1[k], a2[k]});
    const double blo = std::min({b0[k], b1[k], b2[k]}), bhi = std::max({b0[k], b1[k], b2[k]});
    if (ahi < blo || bhi < alo) return false;
  }
  return true;
}

// Pairs reported by the BVH, kept per thread in fixed-size blocks so that growing never copies.
struct PairBlocks {
  static constexpr std::size_t kBlock = std::size_t{1} << 16;
  std::vector<std::vector<uint64_t>> blocks;  // (min face << 32) | max face
  void push(uint64_t key) {
    if (blocks.empty() || blocks.back().size() == kBlock) {
      blocks.emplace_back();
      blocks.back().reserve(kBlock);
    }
    blocks.back().push_back(key);
  }
};

std::atomic<uint64_t> query_generation{0};

struct CollideContext {
  const double* pos;
  const uint32_t* tris;
  const uint32_t* prim_face;  // primitive -> face index
  uint64_t generation;        // unique per query, keys the per-thread cache below
  tbb::enumerable_thread_specific<PairBlocks> pairs;
};

// enumerable_thread_specific::local() is a hash lookup; Embree calls the collision callback once
// per reported pair, so the current thread's buffer is cached, keyed by the query generation.
struct ThreadCache {
  uint64_t generation = 0;
  PairBlocks* blocks = nullptr;
};
thread_local ThreadCache thread_cache;

void bounds_callback(const RTCBoundsFunctionArguments* args) {
  const auto* ctx = static_cast<const CollideContext*>(args->geometryUserPtr);
  const uint32_t* t = ctx->tris + 3 * std::size_t{ctx->prim_face[args->primID]};
  const double* a = vertex(ctx->pos, t[0]);
  const double* b = vertex(ctx->pos, t[1]);
  const double* c = vertex(ctx->pos, t[2]);
  RTCBounds* out = args->bounds_o;
  out->lower_x = round_down(std::min({a[0], b[0], c[0]}));
  out->lower_y = round_down(std::min({a[1], b[1], c[1]}));
  out->lower_z = round_down(std::min({a[2], b[2], c[2]}));
  out->upper_x = round_up(std::max({a[0], b[0], c[0]}));
  out->upper_y = round_up(std::max({a[1], b[1], c[1]}));
  out->upper_z = round_up(std::max({a[2], b[2], c[2]}));
}

// Called by Embree, possibly from several threads at once.
void collide_callback(void* user, RTCCollision* collisions, unsigned int count) {
  auto* ctx = static_cast<CollideContext*>(user);
  if (thread_cache.generation != ctx->generation) {
    thread_cache.blocks = &ctx->pairs.local();
    thread_cache.generation = ctx->generation;
  }
  PairBlocks& out = *thread_cache.blocks;
  for (unsigned int k = 0; k < count; ++k) {
    const unsigned int p0 = collisions[k].primID0;
    const unsigned int p1 = collisions[k].primID1;
    if (p0 == p1) continue;
    const uint64_t f0 = ctx->prim_face[p0];
    const uint64_t f1 = ctx->prim_face[p1];
    const uint32_t* t0 = ctx->tris + 3 * f0;
    const uint32_t* t1 = ctx->tris + 3 * f1;
    if (share_an_index(t0, t1) || !face_boxes_overlap(ctx->pos, t0, t1)) continue;
    out.push(f0 < f1 ? (f0 << 32 | f1) : (f1 << 32 | f0));
  }
}

[[noreturn]] void embree_failure(RTCDevice device, const char* what) {
  const RTCError code = device ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
  throw std::runtime_error(std::string("embree: ") + what + " failed (error " +
                           std::to_string(static_cast<int>(code)) + ")");
}

// Owns the Embree objects for the duration of one query.
struct EmbreeHandles {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~EmbreeHandles() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

void collide(CollideContext& ctx, std::size_t prim_count) {
  EmbreeHandles embree;
  embree.device = rtcNewDevice(nullptr);
  if (!embree.device) embree_failure(nullptr, "rtcNewDevice");
  embree.scene = rtcNewScene(embree.device);
  if (!embree.scene) embree_failure(embree.device, "rtcNewScene");
  // The low-quality (Morton) build is about twice as fast to build and, with its larger
  // leaves, also faster to collide than the SAH build: the BVH is used once.
  rtcSetSceneBuildQuality(embree.scene, RTC_BUILD_QUALITY_LOW);
  RTCGeometry geometry = rtcNewGeometry(embree.device, RTC_GEOMETRY_TYPE_USER);
  if (!geometry) embree_failure(embree.device, "rtcNewGeometry");
  rtcSetGeometryUserPrimitiveCount(geometry, static_cast<unsigned int>(prim_count));
  rtcSetGeometryUserData(geometry, &ctx);
  rtcSetGeometryBoundsFunction(geometry, bounds_callback, &ctx);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(embree.scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(embree.scene);
  if (rtcGetDeviceError(embree.device) != RTC_ERROR_NONE)
    embree_failure(embree.device, "building the BVH");
  rtcCollide(embree.scene, embree.scene, collide_callback, &ctx);
  if (rtcGetDeviceError(embree.device) != RTC_ERROR_NONE)
    embree_failure(embree.device, "rtcCollide");
}

// Results of one fixed chunk of work.
struct ChunkResult {
  std::vector<FacePair> pairs;
  uint64_t candidates = 0;
};

}  // namespace

SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh) {
  SelfIntersectionResult result;
  const std::size_t face_count = mesh.face_count();
  const std::size_t vertex_count = mesh.vertex_count();
  const uint32_t* tris = mesh.triangles.data();
  const double* pos = mesh.positions.data();
  if (face_count < 2) return result;
  if (face_count > std::numeric_limits<uint32_t>::max())
    throw std::length_error("find_self_intersections: more than 2^32-1 faces");
#ifdef GRAVIFIX_SI_TIMING
  auto tick_ = std::chrono::steady_clock::now();
#endif

  // Faces that can take part: indices in range, three distinct corners, not collinear. The
  // others are never reported, so they stay out of the BVH and of the incidence lists.
  std::vector<uint8_t> usable(face_count, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, face_count, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t f = r.begin(); f != r.end(); ++f) {
                        const uint32_t* t = tris + 3 * f;
                        if (t[0] >= vertex_count || t[1] >= vertex_count || t[2] >= vertex_count)
                          continue;
                        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
                        usable[f] = !exact::collinear3d(vertex(pos, t[0]), vertex(pos, t[1]),
                                                        vertex(pos, t[2]));
                      }
                    });
  std::vector<uint32_t> prim_face;
  prim_face.reserve(face_count);
  for (std::size_t f = 0; f < face_count; ++f)
    if (usable[f]) prim_face.push_back(static_cast<uint32_t>(f));
  std::vector<uint8_t>().swap(usable);
  const std::size_t prim_count = prim_face.size();
  if (prim_count < 2) return result;
  SI_TICK("usable");

  // Broad phase: the BVH's reports of pairs without a shared vertex.
  CollideContext ctx{pos, tris, prim_face.data(), ++query_generation, {}};
  collide(ctx, prim_count);
  SI_TICK("collide");

  // Pairs sharing a vertex: vertex -> usable faces, each list in increasing face order.
  std::vector<uint64_t> incidence_offsets(vertex_count + 1, 0);
  for (uint32_t f : prim_face)
    for (int k = 0; k < 3; ++k) ++incidence_offsets[std::size_t{tris[3 * std::size_t{f} + k]} + 1];
  for (std::size_t v = 0; v < vertex_count; ++v) incidence_offsets[v + 1] += incidence_offsets[v];
  std::vector<uint32_t> incident(incidence_offsets[vertex_count]);
  {
    std::vector<uint64_t> cursor(incidence_offsets.begin(), incidence_offsets.end() - 1);
    for (uint32_t f : prim_face)
      for (int k = 0; k < 3; ++k) incident[cursor[tris[3 * std::size_t{f} + k]]++] = f;
  }
  std::vector<uint32_t>().swap(prim_face);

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
            for (const uint32_t* i = first; i != last; ++i) {
              const uint32_t* a = tris + 3 * std::size_t{*i};
              for (const uint32_t* j = i + 1; j != last; ++j) {
                const uint32_t* b = tris + 3 * std::size_t{*j};
                // Visit the pair once, at its smallest shared vertex.
                uint32_t smallest = std::numeric_limits<uint32_t>::max();
                for (int x = 0; x < 3; ++x)
                  if (a[x] < smallest && (a[x] == b[0] || a[x] == b[1] || a[x] == b[2]))
                    smallest = a[x];
                if (smallest != v) continue;
                ++out.candidates;
                if (faces_intersect_improperly_nondegenerate(pos, a, b)) out.pairs.emplace_back(*i, *j);
              }
            }
          }
        }
      });
  std::vector<uint32_t>().swap(incident);
  std::vector<uint64_t>().swap(incidence_offsets);
  SI_TICK("adjacent");

  // Pairs without a shared vertex: bucket the BVH reports by their smaller face (counting sort).
  std::vector<uint64_t> offsets(face_count + 1, 0);
  for (const PairBlocks& local : ctx.pairs)
    for (const std::vector<uint64_t>& block : local.blocks)
      for (uint64_t key : block) ++offsets[(key >> 32) + 1];
  for (std::size_t f = 0; f < face_count; ++f) offsets[f + 1] += offsets[f];
  std::vector<uint32_t> partner(offsets[face_count]);
  {
    std::vector<uint64_t> cursor(offsets.begin(), offsets.end() - 1);
    for (PairBlocks& local : ctx.pairs) {
      for (std::vector<uint64_t>& block : local.blocks) {
        for (uint64_t key : block) partner[cursor[key >> 32]++] = static_cast<uint32_t>(key);
        std::vector<uint64_t>().swap(block);
      }
    }
  }
  constexpr std::size_t kFaceChunk = 4096;
  std::vector<ChunkResult> face_chunks((face_count + kFaceChunk - 1) / kFaceChunk);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, face_chunks.size(), 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t c = r.begin(); c != r.end(); ++c) {
                        ChunkResult& out = face_chunks[c];
                        const std::size_t end = std::min(face_count, (c + 1) * kFaceChunk);
                        for (std::size_t lo = c * kFaceChunk; lo < end; ++lo) {
                          uint32_t* first = partner.data() + offsets[lo];
                          uint32_t* last = partner.data() + offsets[lo + 1];
                          if (first == last) continue;
                          std::sort(first, last);
                          last = std::unique(first, last);
                          out.candidates += static_cast<uint64_t>(last - first);
                          const uint32_t* a = tris + 3 * lo;
                          for (const uint32_t* hi = first; hi != last; ++hi)
                            if (faces_intersect_improperly_nondegenerate(pos, a, tris + 3 * std::size_t{*hi}))
                              out.pairs.emplace_back(static_cast<uint32_t>(lo), *hi);
                        }
                      }
                    });
  SI_TICK("separate");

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
  return result;
}

}  // namespace gravifix
