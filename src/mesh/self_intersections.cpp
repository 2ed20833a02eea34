// Self-intersection search: a float BVH proposes candidate face pairs, exact predicates decide.
//
// Broad phase: Embree's BVH-vs-BVH collision query (rtcCollide, Embree 3) on a user geometry whose
// primitive boxes are the face boxes rounded outward to float. Rounding outward makes every float
// box contain the exact double box, so the float BVH can only propose too many pairs, never too
// few; one extra float step on each side keeps faces that merely touch (a shared vertex, a
// vertex resting on a face) overlapping however Embree compares boxes internally.
// Narrow phase: faces_intersect_improperly_nondegenerate, which only uses exact orient2d /
// orient3d signs (Shewchuk 1997 filters with exact expansion fallback), so no intersection is
// missed or invented by rounding.
//
// Embree's collider reports, for every pair of overlapping leaves, all primitive pairs of the two
// leaves, both (i, j) and (j, i) when a scene is collided with itself. The callback therefore
// applies the per-primitive box test itself, and the candidates are deduplicated after
// normalising each pair to (min, max). Deduplication is a bucket sort by the smaller face index:
// linear time, and the buckets are then decided in parallel in index order, which makes the
// result sorted and independent of the thread count.
#include "self_intersections.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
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
#define SI_TICK(name)                                                                        \
  do {                                                                                       \
    const auto now_ = std::chrono::steady_clock::now();                                      \
    std::fprintf(stderr, "  %-10s %.3f s\n", name, std::chrono::duration<double>(now_ - tick_).count()); \
    tick_ = now_;                                                                            \
  } while (0)
#else
#define SI_TICK(name) (void)0
#endif

namespace gravifix {
namespace {

struct FloatBox {
  float lo[3];
  float hi[3];
};

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kFloatMax = std::numeric_limits<float>::max();

// The largest float <= x, one more step down for the touching margin.
inline float round_down(double x) {
  if (x > kFloatMax) return std::numeric_limits<float>::max();
  if (x < -kFloatMax) return -kInf;
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x) f = std::nextafter(f, -kInf);
  return std::nextafter(f, -kInf);
}

// The smallest float >= x, one more step up.
inline float round_up(double x) {
  if (x < -kFloatMax) return -std::numeric_limits<float>::max();
  if (x > kFloatMax) return kInf;
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, kInf);
  return std::nextafter(f, kInf);
}

inline bool boxes_overlap(const FloatBox& a, const FloatBox& b) {
  return a.lo[0] <= b.hi[0] && b.lo[0] <= a.hi[0] && a.lo[1] <= b.hi[1] && b.lo[1] <= a.hi[1] &&
         a.lo[2] <= b.hi[2] && b.lo[2] <= a.hi[2];
}

struct CollideContext {
  const std::vector<FloatBox>* boxes;      // per primitive
  const std::vector<uint32_t>* prim_face;  // primitive -> face index, increasing
  tbb::enumerable_thread_specific<std::vector<uint64_t>> pairs;  // (min face << 32) | max face
};

void bounds_callback(const RTCBoundsFunctionArguments* args) {
  const auto* ctx = static_cast<const CollideContext*>(args->geometryUserPtr);
  const FloatBox& b = (*ctx->boxes)[args->primID];
  RTCBounds* out = args->bounds_o;
  out->lower_x = b.lo[0];
  out->lower_y = b.lo[1];
  out->lower_z = b.lo[2];
  out->upper_x = b.hi[0];
  out->upper_y = b.hi[1];
  out->upper_z = b.hi[2];
}

// Called by Embree, possibly from several threads at once, with batches of leaf-pair products.
void collide_callback(void* user, RTCCollision* collisions, unsigned int count) {
  auto* ctx = static_cast<CollideContext*>(user);
  const std::vector<FloatBox>& boxes = *ctx->boxes;
  const std::vector<uint32_t>& prim_face = *ctx->prim_face;
  std::vector<uint64_t>& out = ctx->pairs.local();
  for (unsigned int k = 0; k < count; ++k) {
    const unsigned int p0 = collisions[k].primID0;
    const unsigned int p1 = collisions[k].primID1;
    if (p0 == p1 || !boxes_overlap(boxes[p0], boxes[p1])) continue;
    const uint64_t f0 = prim_face[p0];
    const uint64_t f1 = prim_face[p1];
    out.push_back(f0 < f1 ? (f0 << 32 | f1) : (f1 << 32 | f0));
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

}  // namespace

SelfIntersectionResult find_self_intersections(const IndexedMesh& mesh) {
  SelfIntersectionResult result;
  const std::size_t face_count = mesh.face_count();
  const std::size_t vertex_count = mesh.vertex_count();
  const uint32_t* tris = mesh.triangles.data();
  const double* pos = mesh.positions.data();
  if (face_count < 2) return result;
#ifdef GRAVIFIX_SI_TIMING
  auto tick_ = std::chrono::steady_clock::now();
#endif
  if (face_count > std::numeric_limits<uint32_t>::max())
    throw std::length_error("find_self_intersections: more than 2^32-1 faces");

  // Faces that can take part: indices in range, three distinct corners, not collinear. The
  // others can never be reported, so they are kept out of the BVH altogether.
  std::vector<uint8_t> usable(face_count, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, face_count, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t f = r.begin(); f != r.end(); ++f) {
                        const uint32_t* t = tris + 3 * f;
                        if (t[0] >= vertex_count || t[1] >= vertex_count || t[2] >= vertex_count)
                          continue;
                        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
                        usable[f] = !exact::collinear3d(pos + 3 * std::size_t{t[0]},
                                                        pos + 3 * std::size_t{t[1]},
                                                        pos + 3 * std::size_t{t[2]});
                      }
                    });
  std::vector<uint32_t> prim_face;
  prim_face.reserve(face_count);
  for (std::size_t f = 0; f < face_count; ++f)
    if (usable[f]) prim_face.push_back(static_cast<uint32_t>(f));
  std::vector<uint8_t>().swap(usable);
  const std::size_t prim_count = prim_face.size();
  SI_TICK("usable");
  if (prim_count < 2) return result;

  std::vector<FloatBox> boxes(prim_count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, prim_count, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t p = r.begin(); p != r.end(); ++p) {
                        const uint32_t* t = tris + 3 * std::size_t{prim_face[p]};
                        const double* a = pos + 3 * std::size_t{t[0]};
                        const double* b = pos + 3 * std::size_t{t[1]};
                        const double* c = pos + 3 * std::size_t{t[2]};
                        for (int k = 0; k < 3; ++k) {
                          boxes[p].lo[k] = round_down(std::min({a[k], b[k], c[k]}));
                          boxes[p].hi[k] = round_up(std::max({a[k], b[k], c[k]}));
                        }
                      }
                    });

  SI_TICK("boxes");
  // Broad phase.
  CollideContext ctx{&boxes, &prim_face, {}};
  {
    EmbreeHandles embree;
    embree.device = rtcNewDevice(nullptr);
    if (!embree.device) embree_failure(nullptr, "rtcNewDevice");
    embree.scene = rtcNewScene(embree.device);
    if (!embree.scene) embree_failure(embree.device, "rtcNewScene");
    rtcSetSceneBuildQuality(embree.scene, RTC_BUILD_QUALITY_MEDIUM);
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
    SI_TICK("bvh");
    rtcCollide(embree.scene, embree.scene, collide_callback, &ctx);
    if (rtcGetDeviceError(embree.device) != RTC_ERROR_NONE)
      embree_failure(embree.device, "rtcCollide");
  }
  SI_TICK("collide");
  std::vector<FloatBox>().swap(boxes);

  // Bucket the reported pairs by their smaller face index (counting sort).
  std::vector<uint64_t> offsets(face_count + 1, 0);
  for (const std::vector<uint64_t>& local : ctx.pairs)
    for (uint64_t key : local) ++offsets[(key >> 32) + 1];
  for (std::size_t f = 0; f < face_count; ++f) offsets[f + 1] += offsets[f];
  std::vector<uint32_t> partner(offsets[face_count]);
  {
    std::vector<uint64_t> cursor(offsets.begin(), offsets.end() - 1);
    for (std::vector<uint64_t>& local : ctx.pairs) {
      for (uint64_t key : local) partner[cursor[key >> 32]++] = static_cast<uint32_t>(key);
      std::vector<uint64_t>().swap(local);
    }
  }

  SI_TICK("bucket");
  // Narrow phase, in fixed chunks of consecutive lower indices so the output order is fixed.
  constexpr std::size_t kChunk = 2048;
  const std::size_t chunk_count = (face_count + kChunk - 1) / kChunk;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> chunk_pairs(chunk_count);
  std::vector<uint64_t> chunk_candidates(chunk_count, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunk_count, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t c = r.begin(); c != r.end(); ++c) {
                        const std::size_t end = std::min(face_count, (c + 1) * kChunk);
                        uint64_t candidates = 0;
                        for (std::size_t lo = c * kChunk; lo < end; ++lo) {
                          uint32_t* first = partner.data() + offsets[lo];
                          uint32_t* last = partner.data() + offsets[lo + 1];
                          if (first == last) continue;
                          std::sort(first, last);
                          last = std::unique(first, last);
                          candidates += static_cast<uint64_t>(last - first);
                          const uint32_t* a = tris + 3 * lo;
                          for (const uint32_t* hi = first; hi != last; ++hi)
                            if (faces_intersect_improperly_nondegenerate(pos, a,
                                                                         tris + 3 * std::size_t{*hi}))
                              chunk_pairs[c].emplace_back(static_cast<uint32_t>(lo), *hi);
                        }
                        chunk_candidates[c] = candidates;
                      }
                    });

  SI_TICK("exact");
  std::size_t total = 0;
  for (std::size_t c = 0; c < chunk_count; ++c) {
    total += chunk_pairs[c].size();
    result.candidate_pairs += chunk_candidates[c];
  }
  result.pairs.reserve(total);
  for (const auto& pairs : chunk_pairs) result.pairs.insert(result.pairs.end(), pairs.begin(), pairs.end());
  return result;
}

}  // namespace gravifix
