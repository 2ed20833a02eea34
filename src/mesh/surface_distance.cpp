// Point-to-surface distances through Embree point queries, and the sampled comparison of two
// surfaces built on them.
#include "surface_distance.hpp"

#include "spatial_order.hpp"

#include <embree3/rtcore.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <chrono>

#include <algorithm>
#include <bit>
#include <memory>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "closest_point.hpp"
#include "embree_device.hpp"
#include "vec3.hpp"

namespace gravifix {

namespace {

struct Surface {
  const IndexedMesh* mesh;
  // The faces in the BVH (primitive i is face faces[i]) when some face has a non-finite corner;
  // empty when every face is in it (primitive i is face i; no 4 B per face for the usual case).
  std::vector<uint32_t> faces;
  // The float BVH works relative to the mesh's centre: a float has 24 bits, and a scan in
  // georeferenced coordinates (millions of units from the origin) would get boxes and query
  // points rounded by a good part of a unit there. And scaled by a power of two (exact) so the
  // mesh spans about one unit: Embree squares float distances, which overflowed at 1e20 and
  // culled every box (distances came out inf). Distances are computed in double, in place.
  double centre[3] = {0, 0, 0};
  double scale = 1;
  Vec3 corner(uint32_t prim, int k) const {
    const std::size_t f = faces.empty() ? prim : faces[prim];
    const double* p = &mesh->positions[3 * std::size_t(mesh->triangles[3 * f + k])];
    return {p[0], p[1], p[2]};
  }
};

struct Query {
  const Surface* surface;
  Vec3 p;
  double best2 = INFINITY;
  uint32_t prim = UINT32_MAX;  // the primitive at best2
  float slack = 0;  // covers the rounding of the query point to float (relative to the centre)
};

// std::nextafter(f, +INFINITY) for a float, inline: the library call was about 1.5 % of a level
// error pass (six per primitive's bounds, two per search radius). Bit for bit the same result.
float next_up(float f) {
  if (std::isnan(f) || f == INFINITY) return f;
  if (f == 0) return std::numeric_limits<float>::denorm_min();
  const uint32_t b = std::bit_cast<uint32_t>(f);
  return std::bit_cast<float>(f > 0 ? b + 1 : b - 1);
}
float next_down(float f) { return -next_up(-f); }

float down(double x) {
  float f = static_cast<float>(x);
  return f > x ? next_down(f) : f;
}
float up(double x) {
  float f = static_cast<float>(x);
  return f < x ? next_up(f) : f;
}
double distance2(const Query& q, uint32_t prim) {
  const Surface& s = *q.surface;
  const Vec3 c = closest_on_triangle(q.p, s.corner(prim, 0), s.corner(prim, 1), s.corner(prim, 2));
  return dot(q.p - c, q.p - c);
}

// The float search radius for a distance, rounded up and widened by the query point's rounding,
// so nothing within it is culled (the box test is on float bounds padded outwards, see bounds()).
float search_radius(const Query& q, double d) {
  return next_up(up(d * q.surface->scale) + q.slack);
}

// Conservative float bounds of (x - c) * scale: the subtraction's double rounding is far below the
// extra float step, and the scaling is exact.
float down_from(double x, double c, double scale) { return next_down(down((x - c) * scale)); }
float up_from(double x, double c, double scale) { return next_up(up((x - c) * scale)); }

void bounds(const RTCBoundsFunctionArguments* args) {
  const Surface* s = static_cast<const Surface*>(args->geometryUserPtr);
  Vec3 lo = s->corner(args->primID, 0), hi = lo;
  for (int k = 1; k < 3; ++k) {
    const Vec3 c = s->corner(args->primID, k);
    lo = {std::min(lo.x, c.x), std::min(lo.y, c.y), std::min(lo.z, c.z)};
    hi = {std::max(hi.x, c.x), std::max(hi.y, c.y), std::max(hi.z, c.z)};
  }
  const double* c = s->centre;
  const double k = s->scale;
  args->bounds_o->lower_x = down_from(lo.x, c[0], k), args->bounds_o->lower_y = down_from(lo.y, c[1], k);
  args->bounds_o->lower_z = down_from(lo.z, c[2], k);
  args->bounds_o->upper_x = up_from(hi.x, c[0], k), args->bounds_o->upper_y = up_from(hi.y, c[1], k);
  args->bounds_o->upper_z = up_from(hi.z, c[2], k);
}

bool point_query(RTCPointQueryFunctionArguments* args) {
  Query* q = static_cast<Query*>(args->userPtr);
  // Embree hands over every primitive of a leaf its sphere reaches; most are farther than the
  // best so far by their box alone, which is cheaper to test than the closest point. The box's
  // distance is a lower bound of the triangle's (bit for bit: the same differences, squared and
  // summed in the same order, each no larger), so nothing closer is skipped.
  const Surface& s = *q->surface;
  const Vec3 a = s.corner(args->primID, 0), b = s.corner(args->primID, 1), c = s.corner(args->primID, 2);
  auto gap = [](double p, double x, double y, double z) {
    const double lo = std::min({x, y, z}), hi = std::max({x, y, z});
    return p < lo ? lo - p : (p > hi ? p - hi : 0.0);
  };
  const double gx = gap(q->p.x, a.x, b.x, c.x), gy = gap(q->p.y, a.y, b.y, c.y), gz = gap(q->p.z, a.z, b.z, c.z);
  if (gx * gx + gy * gy + gz * gz >= q->best2) return false;
  const Vec3 x = closest_on_triangle(q->p, a, b, c);  // distance2's, with the corners at hand
  const double d2 = dot(q->p - x, q->p - x);
  if (d2 < q->best2) {
    q->best2 = d2;
    q->prim = args->primID;
    args->query->radius = search_radius(*q, std::sqrt(d2));  // shrink the search
    return true;
  }
  return false;
}

DistanceStats stats(const std::vector<double>& d) {
  DistanceStats s;
  s.samples = d.size();
  double sum = 0, sum2 = 0;
  for (double x : d) s.max = std::max(s.max, x), sum += x, sum2 += x * x;
  if (!d.empty()) s.mean = sum / d.size(), s.rms = std::sqrt(sum2 / d.size());
  return s;
}

// The samples of a surface: each vertex a finite face uses (in index order; `vertex_of`, when
// given, gets their indices), then each finite face's centroid. Unreferenced vertices and faces at a
// NaN/Inf vertex are no part of the surface.
std::vector<double> samples_of(const IndexedMesh& m, std::vector<uint32_t>* vertex_of = nullptr) {
  const std::vector<uint8_t> used = surface_vertices(m);
  std::vector<double> pts;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (used[v]) {
      pts.insert(pts.end(), &m.positions[3 * v], &m.positions[3 * v] + 3);
      if (vertex_of) vertex_of->push_back(static_cast<uint32_t>(v));
    }
  for (std::size_t f = 0; f < m.face_count(); ++f)
    if (m.finite_face(f))
      for (int c = 0; c < 3; ++c)
        pts.push_back((m.positions[3 * std::size_t(m.triangles[3 * f]) + c] + m.positions[3 * std::size_t(m.triangles[3 * f + 1]) + c] +
                       m.positions[3 * std::size_t(m.triangles[3 * f + 2]) + c]) / 3.0);
  return pts;
}

}  // namespace

struct SurfaceIndex::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Surface surface;
};

SurfaceIndex::SurfaceIndex(const IndexedMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Surface& s = impl_->surface;
  s.mesh = &mesh;
  std::size_t finite = 0;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) finite += mesh.finite_face(f);
  if (finite == 0) return;
  if (finite < mesh.face_count())
    for (std::size_t f = 0; f < mesh.face_count(); ++f)
      if (mesh.finite_face(f)) s.faces.push_back(static_cast<uint32_t>(f));
  {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (std::size_t i = 0; i < finite; ++i)
      for (int c = 0; c < 3; ++c) {
        const Vec3 p = s.corner(static_cast<uint32_t>(i), c);
        lo[0] = std::min(lo[0], p.x), lo[1] = std::min(lo[1], p.y), lo[2] = std::min(lo[2], p.z);
        hi[0] = std::max(hi[0], p.x), hi[1] = std::max(hi[1], p.y), hi[2] = std::max(hi[2], p.z);
      }
    double extent = 0;
    for (int k = 0; k < 3; ++k) {
      s.centre[k] = 0.5 * lo[k] + 0.5 * hi[k];
      extent = std::max(extent, hi[k] - lo[k]);
    }
    if (extent > 0 && std::isfinite(extent)) s.scale = std::ldexp(1.0, -std::ilogb(extent) - 1);
  }
  impl_->device = shared_embree_device();
  impl_->scene = rtcNewScene(impl_->device);
  // Compact layout, low-quality (Morton) build: `run` holds one index per level (2M faces at the
  // 1M level) beside a block of the clean mesh, and the index is the largest allocation of its
  // error stage. Measured on the 27M run's levels: peak 523 MiB instead of 640, and 4 % faster
  // (45.2 s against 47.1 s), same distances.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_COMPACT);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(finite));
  rtcSetGeometryUserData(g, &impl_->surface);
  rtcSetGeometryBoundsFunction(g, bounds, nullptr);
  rtcSetGeometryPointQueryFunction(g, point_query);
  rtcCommitGeometry(g);
  rtcAttachGeometry(impl_->scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(impl_->scene);
}

SurfaceIndex::~SurfaceIndex() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
}

// Below this many points the visit order is the caller's: sorting would cost more than it saves.
constexpr std::size_t kSpatialFrom = 4096;

double SurfaceIndex::distance(const double* p, uint32_t& hint, double limit) const {
  if (!impl_->scene) return INFINITY;
  Query q{&impl_->surface, {p[0], p[1], p[2]}};
  const double* c = impl_->surface.centre;
  const double k = impl_->surface.scale;  // float space = (p - c) * k
  const double lx = (q.p.x - c[0]) * k, ly = (q.p.y - c[1]) * k, lz = (q.p.z - c[2]) * k;
  RTCPointQuery pq;
  pq.x = static_cast<float>(lx), pq.y = static_cast<float>(ly), pq.z = static_cast<float>(lz);
  pq.time = 0;
  // Rounding the point to float moves it by at most 2^-24 of each coordinate; 1e-6 of their
  // sum is ample.
  q.slack = up((std::abs(lx) + std::abs(ly) + std::abs(lz)) * 1e-6);
  // The hint's face bounds the distance; a limit prunes the search (nothing beyond it is found).
  double lim = limit;
  if (hint != UINT32_MAX) {
    const double d2 = distance2(q, hint);
    if (std::sqrt(d2) <= lim) q.best2 = d2, q.prim = hint, lim = std::sqrt(d2);
  }
  pq.radius = std::isfinite(lim) ? search_radius(q, lim) : std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &pq, &ctx, nullptr, &q);
  if (q.prim != UINT32_MAX) hint = q.prim;
  return std::sqrt(q.best2);
}

std::vector<double> SurfaceIndex::distances(const std::vector<double>& points, const std::vector<double>* limit) const {
  const std::size_t n = points.size() / 3;
  std::vector<double> out(n, INFINITY);
  if (!impl_->scene) return out;
  // Points are visited along a space-filling curve (spatial_order.hpp) whatever order the caller
  // has them in (a mesh whose file order is random), so that this point's distance to the previous
  // point's nearest face bounds its distance: it is usually the answer or close to it, and the
  // first radius prunes most of the BVH. Each result is the same exact minimum in any order.
  const std::vector<uint32_t> order =
      n >= kSpatialFrom ? spatial_vertex_order(points.data(), n, nullptr) : std::vector<uint32_t>{};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    uint32_t hint = UINT32_MAX;
    for (std::size_t at = r.begin(); at < r.end(); ++at) {
      const std::size_t i = order.empty() ? at : order[at];
      out[i] = distance(&points[3 * i], hint, limit ? (*limit)[i] : INFINITY);
    }
  });
  return out;
}

std::vector<double> distances_to_surface(const IndexedMesh& mesh, const std::vector<double>& points) {
  return SurfaceIndex(mesh).distances(points);
}

std::vector<uint8_t> surface_vertices(const IndexedMesh& mesh) {
  std::vector<uint8_t> used(mesh.vertex_count(), 0);
  for (std::size_t f = 0; f < mesh.face_count(); ++f)
    if (mesh.finite_face(f))
      for (int k = 0; k < 3; ++k) used[mesh.triangles[3 * f + k]] = 1;
  return used;
}

std::size_t surface_face_count(const IndexedMesh& mesh) {
  std::size_t n = 0;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) n += mesh.finite_face(f);
  return n;
}

double surface_diagonal(const IndexedMesh& mesh) {
  const std::vector<uint8_t> used = surface_vertices(mesh);
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  bool any = false;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (used[v]) {
      any = true;
      for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], mesh.positions[3 * v + c]), hi[c] = std::max(hi[c], mesh.positions[3 * v + c]);
    }
  if (!any) return 0;
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A surface's vertex samples along a space-filling curve (`used`: its surface vertices, which are
// finite, so spatial_vertex_order puts them first), and, with `faces`, its finite faces by their
// first corner's place on the curve (a counting sort): consecutive samples are then neighbours
// whatever the file's order, and each search starts from the face the previous one found.
void spatial_samples(const IndexedMesh& m, const std::vector<uint8_t>& used, std::vector<uint32_t>& vertices,
                     std::vector<uint32_t>* faces) {
  const std::size_t n_used = static_cast<std::size_t>(std::count(used.begin(), used.end(), uint8_t(1)));
  vertices = spatial_vertex_order(m.positions.data(), m.vertex_count(), used.data());
  vertices.resize(n_used);
  if (!faces) return;
  std::vector<uint32_t> start(m.vertex_count() + 1, 0);  // per vertex by rank: where its faces start
  std::vector<uint32_t> rank(m.vertex_count(), 0);
  for (std::size_t i = 0; i < vertices.size(); ++i) rank[vertices[i]] = static_cast<uint32_t>(i);
  for (std::size_t f = 0; f < m.face_count(); ++f)
    if (m.finite_face(f)) ++start[rank[m.triangles[3 * f]] + 1];
  for (std::size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  faces->assign(start.back(), 0);
  for (std::size_t f = 0; f < m.face_count(); ++f)
    if (m.finite_face(f)) (*faces)[start[rank[m.triangles[3 * f]]]++] = static_cast<uint32_t>(f);
}

void centroid_of(const IndexedMesh& m, std::size_t f, double* c) {
  const auto& P = m.positions;
  const auto& T = m.triangles;
  for (int k = 0; k < 3; ++k)
    c[k] = (P[3 * std::size_t(T[3 * f]) + k] + P[3 * std::size_t(T[3 * f + 1]) + k] + P[3 * std::size_t(T[3 * f + 2]) + k]) / 3.0;
}

// Running max and sums of distances; joined in a fixed tree (parallel_deterministic_reduce), so
// the sums are the same for any thread count.
struct Accumulator {
  double max = 0, sum = 0, sum2 = 0;
  void add(double d) { max = std::max(max, d), sum += d, sum2 += d * d; }
  static Accumulator join(Accumulator a, const Accumulator& b) {
    a.max = std::max(a.max, b.max), a.sum += b.sum, a.sum2 += b.sum2;
    return a;
  }
  DistanceStats stats(uint64_t samples) const {
    DistanceStats s;
    s.samples = samples;
    s.max = max;
    if (samples) s.mean = sum / double(samples), s.rms = std::sqrt(sum2 / double(samples));
    return s;
  }
};

// Samples per leaf of the reduction: one chain of hints, long enough that its first search
// (without a hint) is a small part, short enough to spread over the cores.
constexpr std::size_t kSampleGrain = 4096;

// Sum of f(i) over [0, n), each leaf walking its samples in order with one hint.
template <class F>
Accumulator accumulate(std::size_t n, F&& f) {
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, n, kSampleGrain), Accumulator{},
      [&](const tbb::blocked_range<std::size_t>& r, Accumulator acc) {
        uint32_t hint = UINT32_MAX;
        for (std::size_t i = r.begin(); i < r.end(); ++i) acc.add(f(i, hint));
        return acc;
      },
      Accumulator::join);
}

}  // namespace

SurfaceComparer::SurfaceComparer(const IndexedMesh& a, uint64_t centroid_face_limit)
    : a_(a), start_(std::chrono::steady_clock::now()), index_(a), diagonal_(surface_diagonal(a)),
      centroids_(surface_face_count(a) <= centroid_face_limit) {
  a_surface_ = surface_vertices(a);
  spatial_samples(a, a_surface_, vertex_samples_, centroids_ ? &face_samples_ : nullptr);
  seconds_.index = since(start_);
}

SurfaceComparer::~SurfaceComparer() = default;

SurfaceComparison SurfaceComparer::compare(const IndexedMesh& b, const std::vector<uint32_t>* b_in_a,
                                           CompareSeconds* seconds) const {
  CompareSeconds t;
  auto t0 = std::chrono::steady_clock::now();
  SurfaceComparison r;
  r.diagonal_a = diagonal_;
  const SurfaceIndex ib(b);
  const std::vector<uint8_t> b_used = surface_vertices(b);
  // Vertices B shares with A (same position, on both surfaces): at distance 0 both ways.
  std::vector<uint8_t> a_shared, b_shared;
  if (b_in_a && b_in_a->size() == b.vertex_count()) {
    a_shared.assign(a_.vertex_count(), 0);
    b_shared.assign(b.vertex_count(), 0);
    for (std::size_t v = 0; v < b.vertex_count(); ++v) {
      const uint32_t w = (*b_in_a)[v];
      if (!b_used[v] || w >= a_.vertex_count() || !a_surface_[w]) continue;
      if (std::equal(&b.positions[3 * v], &b.positions[3 * v] + 3, &a_.positions[3 * std::size_t(w)]))
        a_shared[w] = 1, b_shared[v] = 1;
    }
  }
  t.b_index = since(t0);

  t0 = std::chrono::steady_clock::now();
  const std::size_t nv = vertex_samples_.size();
  const Accumulator ab = accumulate(nv + face_samples_.size(), [&](std::size_t i, uint32_t& hint) {
    double p[3];
    if (i < nv) {
      const uint32_t v = vertex_samples_[i];
      if (!a_shared.empty() && a_shared[v]) return 0.0;
      std::copy_n(&a_.positions[3 * std::size_t(v)], 3, p);
    } else {
      centroid_of(a_, face_samples_[i - nv], p);
    }
    return ib.distance(p, hint);
  });
  r.a_to_b = ab.stats(nv + face_samples_.size());
  t.a_to_b = since(t0);

  t0 = std::chrono::steady_clock::now();
  std::vector<uint32_t> bv, bf;
  spatial_samples(b, b_used, bv, &bf);
  r.b_vertex_distance.assign(b.vertex_count(), 0.0);
  const Accumulator ba = accumulate(bv.size() + bf.size(), [&](std::size_t i, uint32_t& hint) {
    if (i < bv.size()) {
      const uint32_t v = bv[i];
      if (!b_shared.empty() && b_shared[v]) return 0.0;  // b_vertex_distance is 0 already
      const double d = index_.distance(&b.positions[3 * std::size_t(v)], hint);
      r.b_vertex_distance[v] = d;
      return d;
    }
    const std::size_t f = bf[i - bv.size()];
    double c[3];
    centroid_of(b, f, c);
    // A corner shared with A is a point of A's surface: the centroid is no farther from it.
    double bound = INFINITY;
    if (!b_shared.empty())
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = b.triangles[3 * f + std::size_t(k)];
        if (!b_shared[v]) continue;
        const double* q = &b.positions[3 * std::size_t(v)];
        bound = std::min(bound, std::sqrt((c[0] - q[0]) * (c[0] - q[0]) + (c[1] - q[1]) * (c[1] - q[1]) + (c[2] - q[2]) * (c[2] - q[2])));
      }
    return std::min(bound, index_.distance(c, hint, bound));
  });
  r.b_to_a = ba.stats(bv.size() + bf.size());
  r.hausdorff = std::max(r.a_to_b.max, r.b_to_a.max);
  t.b_to_a = since(t0);
  if (seconds) *seconds = t;
  return r;
}

SurfaceComparison compare_surfaces(const IndexedMesh& a, const IndexedMesh& b) {
  SurfaceComparison r;
  r.diagonal_a = surface_diagonal(a);
  r.a_to_b = stats(distances_to_surface(b, samples_of(a)));
  std::vector<uint32_t> b_vertices;
  const std::vector<double> bd = distances_to_surface(a, samples_of(b, &b_vertices));
  r.b_to_a = stats(bd);
  r.b_vertex_distance.assign(b.vertex_count(), 0.0);  // the first samples are B's surface vertices
  for (std::size_t i = 0; i < b_vertices.size(); ++i) r.b_vertex_distance[b_vertices[i]] = bd[i];
  r.hausdorff = std::max(r.a_to_b.max, r.b_to_a.max);
  return r;
}

}  // namespace gravifix
