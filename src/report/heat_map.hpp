#pragma once
// Error heat maps: every pixel of a level's picture is coloured by the distance from the point its
// ray hit to the reference (clean) surface, through viridis. Per pixel rather than per vertex: a
// level's vertices are clean vertices (distance 0), its error sits inside its faces.
#include <vector>

#include "../mesh/surface_distance.hpp"
#include "render.hpp"

namespace gravifix::report {

/// Below this share of the diagonal the map shows 0: the status string gives errors to 0.0001 %
/// of the diagonal, and rounding of the hit points must not paint a perfect copy as an error.
inline constexpr double kHeatFloorOfDiagonal = 1e-6;

struct PixelDistances {
  std::vector<double> distance;  // per pixel; NaN for the background
  double max = 0;                // largest distance in the picture
  int max_x = -1, max_y = -1;    // its pixel (first in row order among equals), -1 without hits
};

/// The distance from each hit point of `hits` (on `mesh`) to the surface of `reference`.
PixelDistances pixel_distances(const Hits& hits, const IndexedMesh& mesh, const SurfaceIndex& reference);

/// The same from distances computed elsewhere: `distance[k]` is that of pixel `pixel_of[k]`
/// (hit_points' order) in a picture `width` pixels wide with `pixels` pixels.
PixelDistances pixel_distances(std::size_t pixels, int width, const std::vector<uint32_t>& pixel_of,
                               const std::vector<double>& distance);

/// The shading of heat maps: the colour carries the message, the light only keeps the shape readable.
inline constexpr double kHeatAmbient = 0.55;

/// Per hit pixel (in hit_points' order), the distance from its point to the nearest corner of its
/// face: when the corners are vertices of the reference (a level's are clean vertices), an upper
/// bound of the distance to the reference's surface.
std::vector<double> corner_bounds(const Hits& hits, const IndexedMesh& mesh);

/// The upper end of a map's colour bar: the largest distance shown, at least the floor.
double heat_scale(double max_distance, double diagonal);

/// The shaded heat map: distance / scale through viridis, with the maximum's pixel marked (where
/// it reaches the bar's top: a map wholly under the floor has nothing to point at).
Image heat_picture(const Hits& hits, const IndexedMesh& mesh, const View& view, const PixelDistances& d, double scale);
/// The same from pixel_light(..., kHeatAmbient) kept earlier.
Image heat_picture(const std::vector<float>& light, int width, int height, const PixelDistances& d, double scale);

}  // namespace gravifix::report
