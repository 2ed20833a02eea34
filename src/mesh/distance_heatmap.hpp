#pragma once
// The heatmap `gravifix compare --heatmap` writes: mesh B with each vertex's distance to A as its
// quality and a colour ramp from blue (0) through cyan, green and yellow to red (the largest
// distance from B to A).
#include "mesh/surface_distance.hpp"
#include "core/indexed_mesh.hpp"

namespace gravifix {

/// The distance the ramp's red stands for: the largest from B to A (1 when B lies on A).
double heatmap_top(const SurfaceComparison& comparison);

/// A copy of `b` with `quality` = comparison.b_vertex_distance and RGBA colours on that ramp.
IndexedMesh distance_heatmap(const IndexedMesh& b, const SurfaceComparison& comparison);

}  // namespace gravifix
