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

struct RenderScene::Impl {
  RTCScene scene = nullptr;
  Vec3 origin{};  // the mesh's box centre: Embree's floats are relative to it (georeferenced scans)
};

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
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), std::max<std::size_t>(nv, 1)));
  auto* ib = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), std::max<std::size_t>(nf, 1)));
  if (!vb || !ib) {
    rtcReleaseGeometry(geom);
    rtcReleaseScene(impl_->scene);
    throw std::runtime_error("Embree could not allocate the render buffers");
  }
  vb[0] = vb[1] = vb[2] = 0;
  ib[0] = ib[1] = ib[2] = 0;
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
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nf, 1 << 16), [&](const auto& r) {
    for (std::size_t f = r.begin(); f < r.end(); ++f) {
      const uint32_t* t = &mesh.triangles[3 * f];
      bool ok = t[0] < nv && t[1] < nv && t[2] < nv;
      for (int k = 0; k < 3 && ok; ++k) ok = finite[t[k]] != 0;
      // A face that must not be hit becomes a point, which Embree never hits.
      for (int k = 0; k < 3; ++k) ib[3 * f + std::size_t(k)] = ok ? t[k] : 0;
    }
  });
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
        h.face[i] = rh.hit.primID;
        h.u[i] = rh.hit.u;
        h.v[i] = rh.hit.v;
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
