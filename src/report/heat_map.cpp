#include "heat_map.hpp"

#include <algorithm>
#include <cmath>

#include "colour_map.hpp"

namespace gravifix::report {

PixelDistances pixel_distances(std::size_t pixels, int width, const std::vector<uint32_t>& pixel_of,
                               const std::vector<double>& distance) {
  PixelDistances out;
  out.distance.assign(pixels, NAN);
  for (std::size_t k = 0; k < distance.size(); ++k) {
    const uint32_t i = pixel_of[k];
    out.distance[i] = distance[k];
    if (out.max_x < 0 || distance[k] > out.max) {
      out.max = distance[k];
      out.max_x = int(i % uint32_t(width));
      out.max_y = int(i / uint32_t(width));
    }
  }
  return out;
}

PixelDistances pixel_distances(const Hits& hits, const IndexedMesh& mesh, const SurfaceIndex& reference) {
  std::vector<uint32_t> pixel_of;
  const std::vector<double> pts = hit_points(hits, mesh, &pixel_of);
  return pixel_distances(hits.pixels(), hits.width, pixel_of, reference.distances(pts));
}

std::vector<double> corner_bounds(const Hits& hits, const IndexedMesh& mesh) {
  std::vector<uint32_t> pixel_of;
  const std::vector<double> pts = hit_points(hits, mesh, &pixel_of);
  std::vector<double> out(pixel_of.size());
  for (std::size_t k = 0; k < pixel_of.size(); ++k) {
    const uint32_t* t = &mesh.triangles[3 * std::size_t(hits.face[pixel_of[k]])];
    double best = INFINITY;
    for (int c = 0; c < 3; ++c) {
      const double* q = &mesh.positions[3 * std::size_t(t[c])];
      const double d[3] = {pts[3 * k] - q[0], pts[3 * k + 1] - q[1], pts[3 * k + 2] - q[2]};
      best = std::min(best, std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    }
    out[k] = best;
  }
  return out;
}

double heat_scale(double max_distance, double diagonal) {
  return std::max(max_distance, kHeatFloorOfDiagonal * diagonal);
}

Image heat_picture(const std::vector<float>& light, int width, int height, const PixelDistances& d, double scale) {
  Image img(width, height, Paint{}.background);
  for (std::size_t i = 0; i < light.size(); ++i) {
    if (std::isnan(light[i]) || std::isnan(d.distance[i])) continue;
    const Rgb c = viridis(scale > 0 ? d.distance[i] / scale : 0);
    uint8_t* p = &img.rgb[3 * i];
    p[0] = lit(c.r, light[i]);
    p[1] = lit(c.g, light[i]);
    p[2] = lit(c.b, light[i]);
  }
  if (d.max_x >= 0 && d.max >= scale) draw_marker(img, d.max_x, d.max_y, Rgb{255, 40, 40});
  return img;
}

Image heat_picture(const Hits& hits, const IndexedMesh& mesh, const View& view, const PixelDistances& d, double scale) {
  return heat_picture(pixel_light(hits, mesh, view, kHeatAmbient), hits.width, hits.height, d, scale);
}

}  // namespace gravifix::report
