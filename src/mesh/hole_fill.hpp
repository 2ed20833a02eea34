#pragma once
// Hole triangulation after Liepa 2003 ("Filling holes in meshes"): dynamic programming over the
// boundary polygon that minimises, lexicographically, the worst dihedral angle of the patch
// (against its neighbours and inside the patch) and then its area. Exactly degenerate triangles
// (collinear corners, decided by exact predicates) are never chosen while another triangulation
// exists. Loops longer than HoleFillOptions::max_exact_vertices are split first so the cubic
// search stays fast.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace gravifix {

struct HoleFillOptions {
  /// Loops up to this length get the full O(n^3) search; longer ones are first cut into pieces
  /// along the shortest chords that keep each piece smaller.
  uint32_t max_exact_vertices = 200;
};

struct HoleLoop {
  /// Vertex ids in patch order: the patch contains, for each i, a triangle with the directed edge
  /// loop[i] -> loop[(i+1) % n], oriented consistently with it (so the patch continues the
  /// surface's orientation when the loop runs opposite to the surrounding faces' boundary edges).
  std::vector<uint32_t> vertices;
  /// For each loop edge i, the third corner of the existing face across it, or kNoVertex.
  /// Used for the dihedral-angle term at the patch border.
  std::vector<uint32_t> opposite;
};

inline constexpr uint32_t kNoVertex = UINT32_MAX;

/// Triangles (as vertex ids) of the patch for `loop`, n-2 of them for a loop of n vertices.
/// `positions` holds xyz per vertex. A loop with fewer than 3 vertices gives no triangles.
/// `mesh_edges`, when given, lists pairs of loop vertices already joined by an edge of the
/// surrounding mesh (not a loop edge): a patch edge there would give that edge a third face, so
/// such chords are avoided like repeated edges (tier 2 of the weight).
std::vector<std::array<uint32_t, 3>> triangulate_hole(
    const double* positions, const HoleLoop& loop, const HoleFillOptions& options = {},
    const std::vector<std::pair<uint32_t, uint32_t>>* mesh_edges = nullptr);

}  // namespace gravifix
