#pragma once
// Before the global QEM pass of `run`: the stitched mesh, reduced piece by piece when it is larger
// than the global pass can hold. The stitched mesh carries the border band at full resolution
// (every cluster locked its vertices shared with the band), and the band grows with the number of
// clusters: at 60M faces it was 1.3M faces. Here the pieces are the partition's kd cells again
// (faces by the cell of their centroid) and only the vertices on a piece wall — one line of
// vertices, not a band — are locked, so the band's vertices get simplified like the rest.
#include <cstdint>
#include <vector>

#include "kd_cells.hpp"
#include "core/indexed_mesh.hpp"

namespace gravifix {

struct PiecewiseResult {
  IndexedMesh mesh;                     // positions, colours, quality, face flags copied exactly
  std::vector<uint32_t> original_index; // per vertex: its index in the input mesh
  uint64_t pieces = 0, pieces_simplified = 0, pieces_not_manifold = 0;
  uint64_t wall_vertex_copies = 0;      // copies of wall vertices with several fans in a piece (locked_fans.hpp)
  double seconds = 0;
};

/// Reduces `mesh` to about `target` vertices (the wall vertices kept whole: the free vertices of
/// every piece go by the same ratio). One piece's QEM pass in memory at a time; deterministic.
PiecewiseResult simplify_in_pieces(const IndexedMesh& mesh, const KdCells& cells, uint64_t target);

}  // namespace gravifix
