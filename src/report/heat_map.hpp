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

/// The upper end of a map's colour bar: the largest distance shown, at least the floor.
double heat_scale(double max_distance, double diagonal);

/// The shaded heat map: distance / scale through viridis, with the maximum's pixel marked.
Image heat_picture(const Hits& hits, const IndexedMesh& mesh, const View& view, const PixelDistances& d, double scale);

}  // namespace gravifix::report
