#pragma once
// Patch refinement after P. Liepa, "Filling holes in meshes", Eurographics Symposium on Geometry
// Processing 2003, section 4 ("Refinement"). triangulate_hole (hole_fill.hpp) only uses the loop's
// vertices, so a large hole gets long thin triangles; this inserts vertices inside the patch until
// its triangles are about as large as the edges around the hole, and keeps the patch Delaunay-like
// by edge flips. The loop edges are never changed, so the patch still fits the surrounding mesh.
#include <array>
#include <cstdint>
#include <numbers>
#include <vector>

namespace gravifix {

struct PatchRefineOptions {
  /// Liepa's density factor alpha (sqrt(2) in the paper). A triangle with centroid c is split at c
  /// when, for each of its corners m, alpha * |c - m| exceeds both sigma(c) and sigma(m), sigma
  /// being the local scale (mean edge length) described at refine_patch. Larger values give more,
  /// smaller triangles; a value that is not positive (or NaN) never splits.
  double density = std::numbers::sqrt2;
  /// Upper bound on the vertices added, whatever the scales say (also guards a tiny scale).
  uint32_t max_new_vertices = 100000;
  /// Optional, default off (not part of Liepa's refinement): Gauss-Seidel sweeps of the uniform
  /// umbrella operator over the new vertices only (each moves to the mean of its neighbours; loop
  /// vertices stay fixed), in vertex order, after the refinement. This is membrane fairing: it
  /// converges to the discrete harmonic patch, which flattens bumps, and it can fold triangles
  /// over a strongly non-convex loop. Liepa's own fairing (a scale-dependent bi-Laplacian solve)
  /// is not implemented.
  uint32_t fairing_iterations = 0;
};

struct RefinedPatch {
  /// xyz of the vertices the refinement added, in creation order: vertex k has id first_new_id + k.
  std::vector<double> new_positions;
  /// The refined patch (loop and new vertex ids), oriented like the input patch: every loop edge
  /// is the same directed edge of exactly one triangle as in the input, and every other edge is
  /// shared by two triangles in opposite directions.
  std::vector<std::array<uint32_t, 3>> triangles;
};

/// Refines `patch`, a triangulation of the hole bounded by `loop` (as triangulate_hole returns it),
/// after Liepa 2003, section 4:
///  - every vertex has a scale sigma: loop vertex i gets loop_scale[i], the mean length of its edges
///    outside the patch; a new vertex gets the mean sigma of the triangle it splits;
///  - repeat: every triangle present at the start of the pass is split 1-to-3 at its centroid when
///    the density test of PatchRefineOptions::density holds, and the three edges of the split
///    triangle are relaxed; after the pass every interior edge is relaxed until none flips; the
///    refinement stops after a pass that split nothing (so a patch that needs no split comes back
///    unchanged, in the same triangle order) or when max_new_vertices were added.
///  - relaxing an edge flips it when it is not locally Delaunay (the two angles opposite it sum to
///    more than pi, with a small tolerance so cocircular quads do not flip back and forth). Never
///    flipped: loop edges; flips that would create an existing edge, an exactly degenerate triangle
///    (exact::collinear3d), a triangle whose normal turns against the quad's, or a new edge between
///    two loop vertices (the surrounding mesh, which this function does not see, may already hold
///    that edge).
/// New vertices are centroids of patch triangles, so they lie on the patch's surface as it was when
/// they were added (with fairing_iterations > 0 they are then moved, see PatchRefineOptions).
///
/// `positions` holds xyz per vertex and must cover every loop vertex id. A loop id may repeat (its
/// sigma is then the mean of its entries). Scale entries that are missing, not finite or not
/// positive are replaced by the mean of the valid ones. The input patch is returned unchanged (and
/// nothing is added) when there is nothing to refine safely: a loop of fewer than 3 vertices, no
/// valid scale, a non-finite loop position, or a patch triangle with a repeated id, a vertex not on
/// the loop, or a directed edge another triangle also has. Deterministic: the output depends only on
/// the arguments. New ids stay below UINT32_MAX (max_new_vertices is clamped accordingly).
RefinedPatch refine_patch(const double* positions, uint32_t first_new_id, const std::vector<uint32_t>& loop,
                          const std::vector<double>& loop_scale,
                          const std::vector<std::array<uint32_t, 3>>& patch,
                          const PatchRefineOptions& options = {});

}  // namespace gravifix
