#include "heat_map.hpp"

#include <algorithm>
#include <cmath>

#include "colour_map.hpp"

namespace gravifix::report {

PixelDistances pixel_distances(const Hits& hits, const IndexedMesh& mesh, const SurfaceIndex& reference) {
  PixelDistances out;
  out.distance.assign(hits.pixels(), NAN);
  std::vector<uint32_t> pixel_of;
  const std::vector<double> pts = hit_points(hits, mesh, &pixel_of);
  const std::vector<double> d = reference.distances(pts);
  for (std::size_t k = 0; k < d.size(); ++k) {
    const uint32_t i = pixel_of[k];
    out.distance[i] = d[k];
    if (out.max_x < 0 || d[k] > out.max) {
      out.max = d[k];
      out.max_x = int(i % uint32_t(hits.width));
      out.max_y = int(i / uint32_t(hits.width));
    }
  }
  return out;
}

double heat_scale(double max_distance, double diagonal) {
  return std::max(max_distance, kHeatFloorOfDiagonal * diagonal);
}

Image heat_picture(const Hits& hits, const IndexedMesh& mesh, const View& view, const PixelDistances& d, double scale) {
  std::vector<Rgb> base(hits.pixels());
  for (std::size_t i = 0; i < base.size(); ++i)
    if (!std::isnan(d.distance[i])) base[i] = viridis(scale > 0 ? d.distance[i] / scale : 0);
  Paint paint;
  paint.pixel_base = &base;
  paint.ambient = 0.55;  // the colour carries the message; shading only keeps the shape readable
  Image img = shade(hits, mesh, view, paint);
  // The marker goes where the bar's top is reached: the largest error of the level (a map of
  // errors under the floor has nothing to point at).
  if (d.max_x >= 0 && d.max >= scale) draw_marker(img, d.max_x, d.max_y, Rgb{255, 40, 40});
  return img;
}

}  // namespace gravifix::report
