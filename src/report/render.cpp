#include "render.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "../mesh/embree_device.hpp"

namespace gravifix::report {
namespace {

double dot(const double* a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

bool finite3(const double* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

}  // namespace

// The BVH's primitives are quads, each two faces that follow each other in the mesh and share an
// edge (or one face alone): Embree's build, most of a picture's cost, takes half the primitives
// (a scan's consecutive faces are nearly always such pairs). Embree treats a quad v0 v1 v2 v3 as
// exactly the triangles (v0, v1, v3) and (v2, v3, v1), so a pair (a, b, c) + (d, c, b) is the
// quad a b d c, and a face alone (a, b, c) is a b c c, whose second triangle has no area. A hit
// reports the quad's parameters (u, v): the first triangle when u + v <= 1, with weights
// (1 - u - v, u, v) on (v0, v1, v3); else the second, with weights (u + v - 1, 1 - u, 1 - v) on
// (v2, v3, v1) (Embree's quad parametrisation, p0 + u (p1 - p0) + v (p3 - p0) on the first).
struct RenderScene::Impl {
  RTCScene scene = nullptr;
  Vec3 origin{};  // the mesh's box centre: Embree's floats are relative to it (georeferenced scans)
  std::vector<uint32_t> quad;       // 4 vertex indices per quad
  std::vector<uint32_t> quad_face;  // per quad: the faces of its first and second triangle (kNoHit: none)
};

namespace {

// The corner of face `a` (3 indices) that face `b` does not have, when the two share exactly an
// edge; -1 otherwise.
int corner_off_shared_edge(const uint32_t* a, const uint32_t* b) {
  int off = -1, shared = 0;
  for (int k = 0; k < 3; ++k) {
    const bool in_b = a[k] == b[0] || a[k] == b[1] || a[k] == b[2];
    shared += in_b;
    if (!in_b) off = k;
  }
  return shared == 2 ? off : -1;
}

uint32_t corner_not_in(const uint32_t* b, const uint32_t* a) {
  for (int k = 0; k < 3; ++k)
    if (b[k] != a[0] && b[k] != a[1] && b[k] != a[2]) return b[k];
  return b[0];
}

}  // namespace

RenderScene::RenderScene(const IndexedMesh& mesh) : mesh_(mesh), impl_(std::make_unique<Impl>()) {
  const std::size_t nv = mesh.vertex_count(), nf = mesh.face_count();
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t v = 0; v < nv; ++v) {
    const double* p = &mesh.positions[3 * v];
    if (!finite3(p)) continue;
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  if (lo[0] <= hi[0])
    for (int k = 0; k < 3; ++k) impl_->origin[std::size_t(k)] = (lo[k] + hi[k]) / 2;
  RTCDevice device = shared_embree_device();
  impl_->scene = rtcNewScene(device);
  // Compact: the BVH in less memory (70 MB less for 2M faces) at the same cost, measured.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_COMPACT);
  // One picture traces under a million rays: the quick Morton build costs less than the rays it
  // would save (measured in docs/benchmarks.md).
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_QUAD);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), std::max<std::size_t>(nv, 1)));
  if (!vb) {
    rtcReleaseGeometry(geom);
    rtcReleaseScene(impl_->scene);
    throw std::runtime_error("Embree could not allocate the render buffers");
  }
  vb[0] = vb[1] = vb[2] = 0;
  // One byte per vertex for the faces' test below: their corners are read in face order, and a
  // byte array stays in cache where the positions (24 bytes a vertex) do not.
  std::vector<uint8_t> finite(nv);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 1 << 16), [&](const auto& r) {
    for (std::size_t v = r.begin(); v < r.end(); ++v) {
      const double* p = &mesh.positions[3 * v];
      finite[v] = finite3(p);
      for (int k = 0; k < 3; ++k) vb[3 * v + std::size_t(k)] = finite[v] ? float(p[k] - impl_->origin[std::size_t(k)]) : 0.f;
    }
  });
  // A face that must not be hit (an index out of range, a corner at NaN/Inf, a repeated index:
  // no area) is left out.
  auto usable = [&](std::size_t f) {
    const uint32_t* t = &mesh.triangles[3 * f];
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv || t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return false;
    return finite[t[0]] && finite[t[1]] && finite[t[2]];
  };
  std::vector<uint32_t>& quad = impl_->quad;
  std::vector<uint32_t>& quad_face = impl_->quad_face;
  quad.reserve(2 * nf + 4);
  quad_face.reserve(nf + 2);
  for (std::size_t f = 0; f < nf; ++f) {
    if (!usable(f)) continue;
    const uint32_t* a = &mesh.triangles[3 * f];
    const int k = f + 1 < nf && usable(f + 1) ? corner_off_shared_edge(a, a + 3) : -1;
    if (k < 0) {
      quad.insert(quad.end(), {a[0], a[1], a[2], a[2]});
      quad_face.insert(quad_face.end(), {uint32_t(f), kNoHit});
      continue;
    }
    const uint32_t v0 = a[k], v1 = a[(k + 1) % 3], v3 = a[(k + 2) % 3];
    quad.insert(quad.end(), {v0, v1, corner_not_in(a + 3, a), v3});
    quad_face.insert(quad_face.end(), {uint32_t(f), uint32_t(f + 1)});
    ++f;
  }
  if (quad.empty()) {  // Embree wants a buffer: one quad at a point, never hit
    quad.assign(4, 0);
    quad_face.assign(2, kNoHit);
  }
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, quad.data(), 0, 4 * sizeof(uint32_t),
                             quad.size() / 4);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
}

RenderScene::~RenderScene() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
}

Hits RenderScene::trace(const View& view, int width, int height) const {
  Hits h;
  h.width = width;
  h.height = height;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  h.face.assign(n, kNoHit);
  h.u.assign(n, 0);
  h.v.assign(n, 0);
  h.depth.assign(n, INFINITY);
  const Vec3& o = impl_->origin;
  const double c[3] = {view.center[0] - o[0], view.center[1] - o[1], view.center[2] - o[2]};
  const double px = 2 * view.half_width / width, py = 2 * view.half_height / height;
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 4), [&](const tbb::blocked_range<int>& rows) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int y = rows.begin(); y < rows.end(); ++y) {
      const double sy = view.half_height - (y + 0.5) * py;
      for (int x = 0; x < width; ++x) {
        const double sx = -view.half_width + (x + 0.5) * px;
        RTCRayHit rh{};
        rh.ray.org_x = float(c[0] + sx * view.right[0] + sy * view.up[0]);
        rh.ray.org_y = float(c[1] + sx * view.right[1] + sy * view.up[1]);
        rh.ray.org_z = float(c[2] + sx * view.right[2] + sy * view.up[2]);
        rh.ray.dir_x = float(view.direction[0]);
        rh.ray.dir_y = float(view.direction[1]);
        rh.ray.dir_z = float(view.direction[2]);
        rh.ray.tnear = 0;
        rh.ray.tfar = INFINITY;
        rh.ray.mask = UINT32_MAX;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(impl_->scene, &ctx, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
        const uint32_t* q = &impl_->quad[4 * std::size_t(rh.hit.primID)];
        const float u = rh.hit.u, v = rh.hit.v;
        // A face alone has no second triangle: a u + v rounded past 1 on its far edge is its own.
        const uint32_t* faces = &impl_->quad_face[2 * std::size_t(rh.hit.primID)];
        const bool second = u + v > 1.0f && faces[1] != kNoHit;
        const uint32_t f = faces[second ? 1 : 0];
        if (f == kNoHit) continue;
        // The weights on the hit triangle's quad corners, then on the face's own corners.
        const uint32_t corner[3] = {second ? q[2] : q[0], second ? q[3] : q[1], second ? q[1] : q[3]};
        const float weight[3] = {second ? u + v - 1.0f : 1.0f - u - v, second ? 1.0f - u : u, second ? 1.0f - v : v};
        auto weight_of = [&](uint32_t vertex) {
          return vertex == corner[0] ? weight[0] : vertex == corner[1] ? weight[1] : weight[2];
        };
        const uint32_t* t = &mesh_.triangles[3 * std::size_t(f)];
        h.face[i] = f;
        h.u[i] = weight_of(t[1]);
        h.v[i] = weight_of(t[2]);
        h.depth[i] = rh.ray.tfar;
      }
    }
  });
  return h;
}

namespace {

// The light that reaches pixel i's surface: ambient + (1 - ambient) * Lambert, two-sided (a face
// seen from behind, through a hole or edge-on, is lit as its front). Rounded to float, as
// pixel_light keeps it, so a picture shaded later from the stored light is the same.
float light_at(const Hits& hits, std::size_t i, const IndexedMesh& mesh, const View& view, double ambient) {
  const uint32_t* t = &mesh.triangles[3 * std::size_t(hits.face[i])];
  const double *a = &mesh.positions[3 * std::size_t(t[0])], *b = &mesh.positions[3 * std::size_t(t[1])],
               *c = &mesh.positions[3 * std::size_t(t[2])];
  const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
  double lambert = 0;
  if (len > 0) {
    double s = 1 / len;
    if (dot(nrm, view.direction) > 0) s = -s;
    for (double& x : nrm) x *= s;
    lambert = std::max(0.0, dot(nrm, view.light));
  }
  return float(ambient + (1 - ambient) * lambert);
}

}  // namespace

uint8_t lit(uint8_t channel, float light) {
  return uint8_t(std::clamp(std::lround(double(channel) * double(light)), 0L, 255L));
}

std::vector<float> pixel_light(const Hits& hits, const IndexedMesh& mesh, const View& view, double ambient) {
  std::vector<float> out(hits.pixels(), NAN);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hits.pixels(), 1 << 14), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i)
      if (hits.face[i] != kNoHit) out[i] = light_at(hits, i, mesh, view, ambient);
  });
  return out;
}

Image shade(const Hits& hits, const IndexedMesh& mesh, const View& view, const Paint& paint) {
  Image img(hits.width, hits.height, paint.background);
  const bool colours = paint.vertex_colours && mesh.has_colors();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hits.pixels(), 1 << 14), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const uint32_t f = hits.face[i];
      if (f == kNoHit) continue;
      const uint32_t* t = &mesh.triangles[3 * std::size_t(f)];
      const float light = light_at(hits, i, mesh, view, paint.ambient);
      Rgb base = paint.base;
      const uint8_t cls = paint.face_class ? (*paint.face_class)[f] : 0;
      if (cls > 0 && cls <= paint.palette.size()) {
        base = paint.palette[cls - 1];
      } else if (paint.pixel_base) {
        base = (*paint.pixel_base)[i];
      } else if (colours) {
        const double w[3] = {1.0 - double(hits.u[i]) - double(hits.v[i]), double(hits.u[i]), double(hits.v[i])};
        double rgb[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k)
          for (int ch = 0; ch < 3; ++ch) rgb[ch] += w[k] * mesh.colors[4 * std::size_t(t[k]) + std::size_t(ch)];
        base = {uint8_t(std::clamp(std::lround(rgb[0]), 0L, 255L)), uint8_t(std::clamp(std::lround(rgb[1]), 0L, 255L)),
                uint8_t(std::clamp(std::lround(rgb[2]), 0L, 255L))};
      }
      uint8_t* p = &img.rgb[3 * i];
      p[0] = lit(base.r, light);
      p[1] = lit(base.g, light);
      p[2] = lit(base.b, light);
    }
  });
  return img;
}

std::vector<double> hit_points(const Hits& hits, const IndexedMesh& mesh, std::vector<uint32_t>* pixel_of) {
  std::vector<double> pts;
  if (pixel_of) pixel_of->clear();
  for (std::size_t i = 0; i < hits.pixels(); ++i) {
    const uint32_t f = hits.face[i];
    if (f == kNoHit) continue;
    const uint32_t* t = &mesh.triangles[3 * std::size_t(f)];
    const double w[3] = {1.0 - double(hits.u[i]) - double(hits.v[i]), double(hits.u[i]), double(hits.v[i])};
    for (int k = 0; k < 3; ++k) {
      double x = 0;
      for (int c = 0; c < 3; ++c) x += w[c] * mesh.positions[3 * std::size_t(t[c]) + std::size_t(k)];
      pts.push_back(x);
    }
    if (pixel_of) pixel_of->push_back(uint32_t(i));
  }
  return pts;
}

void draw_edges(Image& image, const Hits& hits, const View& view, const IndexedMesh& mesh,
                const std::vector<std::pair<uint32_t, uint32_t>>& edges, Rgb colour) {
  const double px = 2 * view.half_width / image.width, py = 2 * view.half_height / image.height;
  const double tolerance = 2 * std::max(px, py);
  auto project = [&](uint32_t v, double out[3]) {
    const double* p = &mesh.positions[3 * std::size_t(v)];
    const double d[3] = {p[0] - view.center[0], p[1] - view.center[1], p[2] - view.center[2]};
    out[0] = (dot(d, view.right) + view.half_width) / px - 0.5;
    out[1] = (view.half_height - dot(d, view.up)) / py - 0.5;
    out[2] = dot(d, view.direction);
  };
  for (const auto& [a, b] : edges) {
    double pa[3], pb[3];
    project(a, pa);
    project(b, pb);
    if (!std::isfinite(pa[0] + pa[1] + pb[0] + pb[1])) continue;
    const int steps = int(std::ceil(std::max(std::abs(pb[0] - pa[0]), std::abs(pb[1] - pa[1])) * 2)) + 1;
    if (steps > 4 * (image.width + image.height)) continue;  // an edge far outside the picture
    for (int s = 0; s <= steps; ++s) {
      const double f = double(s) / steps;
      const double x = pa[0] + (pb[0] - pa[0]) * f, y = pa[1] + (pb[1] - pa[1]) * f, z = pa[2] + (pb[2] - pa[2]) * f;
      const int ix = int(std::lround(x)), iy = int(std::lround(y));
      if (ix < 0 || iy < 0 || ix >= image.width || iy >= image.height) continue;
      const std::size_t i = std::size_t(iy) * std::size_t(image.width) + std::size_t(ix);
      if (hits.face[i] != kNoHit && double(hits.depth[i]) + tolerance < z) continue;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx)
          if (ix + dx < image.width && iy + dy < image.height) image.set(ix + dx, iy + dy, colour);
    }
  }
}

void draw_face_rings(Image& image, const Hits& hits, const View& view, const IndexedMesh& mesh,
                     const std::vector<uint32_t>& faces, Rgb colour) {
  const double px = 2 * view.half_width / image.width, py = 2 * view.half_height / image.height;
  const double tolerance = 2 * std::max(px, py);
  std::vector<std::pair<int, int>> drawn;
  for (uint32_t f : faces) {
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) c[j] += mesh.positions[3 * std::size_t(mesh.triangles[3 * std::size_t(f) + std::size_t(k)]) + std::size_t(j)] / 3;
    const double d[3] = {c[0] - view.center[0], c[1] - view.center[1], c[2] - view.center[2]};
    const double fx = (dot(d, view.right) + view.half_width) / px - 0.5, fy = (view.half_height - dot(d, view.up)) / py - 0.5;
    if (!std::isfinite(fx + fy)) continue;
    const int x = int(std::lround(fx)), y = int(std::lround(fy));
    if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
    const std::size_t i = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
    if (hits.face[i] != kNoHit && double(hits.depth[i]) + tolerance < dot(d, view.direction)) continue;  // hidden
    bool near = false;
    for (const auto& [dx, dy] : drawn) near |= (dx - x) * (dx - x) + (dy - y) * (dy - y) < 16 * 16;
    if (near) continue;
    drawn.emplace_back(x, y);
    draw_marker(image, x, y, colour);
  }
}

void draw_marker(Image& image, int x, int y, Rgb colour) {
  for (int dy = -14; dy <= 14; ++dy)
    for (int dx = -14; dx <= 14; ++dx) {
      const int X = x + dx, Y = y + dy;
      if (X < 0 || Y < 0 || X >= image.width || Y >= image.height) continue;
      const double r = std::sqrt(double(dx * dx + dy * dy));
      if (r >= 8 && r < 11) image.set(X, Y, colour);
      else if ((r >= 6.5 && r < 8) || (r >= 11 && r < 12.5)) image.set(X, Y, Rgb{0, 0, 0});
    }
}

}  // namespace gravifix::report
