#include "mesh/distance_heatmap.hpp"

#include <algorithm>
#include <cmath>

namespace gravifix {

namespace {

// Blue (0) -> cyan -> green -> yellow -> red (max): the usual error ramp.
void ramp(double t, uint8_t* rgba) {
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(2.0 * t - 0.5, 0.0, 1.0);
  const double g = t < 0.5 ? std::clamp(2.0 * t, 0.0, 1.0) : std::clamp(2.0 - 2.0 * t, 0.0, 1.0);
  const double b = std::clamp(1.0 - 2.0 * t, 0.0, 1.0);
  rgba[0] = static_cast<uint8_t>(std::lround(255 * r));
  rgba[1] = static_cast<uint8_t>(std::lround(255 * g));
  rgba[2] = static_cast<uint8_t>(std::lround(255 * b));
  rgba[3] = 255;
}

}  // namespace

double heatmap_top(const SurfaceComparison& c) {
  return c.b_to_a.max > 0 ? c.b_to_a.max : 1;
}

IndexedMesh distance_heatmap(const IndexedMesh& b, const SurfaceComparison& c) {
  IndexedMesh out = b;
  out.quality.assign(c.b_vertex_distance.begin(), c.b_vertex_distance.end());
  out.colors.resize(4 * out.vertex_count());
  const double top = heatmap_top(c);
  for (std::size_t v = 0; v < out.vertex_count(); ++v) ramp(c.b_vertex_distance[v] / top, &out.colors[4 * v]);
  return out;
}

}  // namespace gravifix
