#pragma once
// QEM simplification (Garland & Heckbert, "Surface Simplification Using Quadric Error Metrics",
// SIGGRAPH 1997) by half-edge collapse: every collapse removes one vertex and keeps the other
// exactly, so no position, colour or other attribute is ever invented. One collapse sequence runs
// from the input down to the smallest target and emits a snapshot at each target, so the levels
// are nested: every vertex of a coarser level is a vertex of each finer level and of the input.
#include <cstdint>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// Collapse order; both are deterministic and apply the same quadrics and checks.
/// `greedy` always collapses the globally cheapest valid candidate (an indexed heap).
/// `passes` (default) takes, in each pass, the candidates under the cost of the cheapest quarter
/// and collapses them in vertex order: memory is walked in order rather than at random, about
/// 3x faster than greedy on the 4M-face scan sample at the same max error; on large meshes a pass
/// runs on all cores (SimplifyOptions::parallel_from_vertices). A vertex keeps at most one
/// collapse per pass; small and serial passes also hold back the rings of their collapses.
enum class SimplifyOrder { passes, greedy };

struct SimplifyOptions {
  /// Live vertex counts at which a snapshot is emitted, any order (sorted descending inside).
  /// Targets >= the input's vertex count are skipped (no level is produced for them).
  std::vector<uint64_t> targets;
  /// Weight of the constraint quadric of a native boundary edge (the plane through the edge,
  /// perpendicular to its face), times the squared edge length; face quadrics are weighted by
  /// area, so 10 makes moving a hole's outline ten times dearer than bending the surface.
  double boundary_weight = 10.0;
  /// A collapse is rejected when a surviving face's normal turns by more than this. Flips are
  /// always rejected, so values above 90 act as 90.
  double max_normal_turn_degrees = 60.0;
  /// Triangle quality 4*sqrt(3)*area / (sum of squared edge lengths), 1 for an equilateral
  /// triangle, about sqrt(3)*angle for a needle. A collapse is rejected when the worst of the faces
  /// it moves ends below this and worse than the worst of them was (so a mesh made of needles can
  /// still be simplified as long as it does not get worse). 0.05 is a needle of about 1.7 degrees.
  double min_triangle_quality = 0.05;
  /// Optional, one flag per input vertex: a locked vertex is never removed (half-edge collapse
  /// never moves a kept vertex, so locked vertices also never move).
  const std::vector<uint8_t>* locked = nullptr;
  SimplifyOrder order = SimplifyOrder::passes;
  /// Pass order only: from this many input vertices on, the passes with at least 1/16 of this
  /// many candidates run chunk by chunk on all cores. The output then differs from the serial
  /// order's (a few collapses are taken in another order) but still never depends on the number
  /// of threads. 0 makes every pass parallel (tests use it to reach every path on small meshes).
  uint64_t parallel_from_vertices = 65536;
  /// Optional, one flag per input face: collapses that move a flagged face (or a face such a
  /// collapse moved before) are tested exactly against the other flagged faces near them, and
  /// rejected when the moved faces would cut through one (simplify/intersection_guard.hpp).
  /// simplify_guarded (guarded_simplify.hpp) sets it around the crossings of an unguarded run.
  const std::vector<uint8_t>* watch = nullptr;
  /// simplify_guarded locks the copies of a vertex split at a texture seam (seam_locks.hpp) in
  /// addition to `locked`, so that the seam does not tear.
  bool lock_seams = true;
  /// Each level's nx ny nz are its own area-weighted normals (added as float when the input has
  /// none) instead of the input vertices' values (`--recompute-normals`).
  bool recompute_normals = false;
};

/// Collapses rejected per reason. `locked` and `boundary` are static rules applied when a
/// vertex's best collapse is (re)computed: they count evaluations of a locked vertex, and
/// evaluations where a boundary vertex's cheapest direction was an interior edge. The others
/// count queue tops that failed the check.
struct SimplifyRejections {
  uint64_t locked = 0;         // a locked vertex was evaluated (it is never queued)
  uint64_t boundary = 0;       // a boundary vertex would have left its boundary (interior edge)
  uint64_t boundary_loop = 0;  // a boundary loop of 3 edges would collapse
  uint64_t link = 0;           // link condition: the result would be non-manifold / duplicate faces
  uint64_t normal = 0;         // a face would flip or turn more than max_normal_turn_degrees
  uint64_t needle = 0;         // a face would become degenerate or a needle
  uint64_t intersection = 0;   // a moved face would cut through a nearby part (IntersectionGuard)
  uint64_t total() const { return locked + boundary + boundary_loop + link + normal + needle + intersection; }
};

struct SimplifyLevel {
  uint64_t target = 0;
  bool reached = false;                 // false: no valid collapse was left above the target
  IndexedMesh mesh;                     // compacted; colours/quality/face flags copied exactly
  std::vector<uint32_t> original_index; // per snapshot vertex: its index in the input mesh
  uint64_t vertices = 0;                // achieved counts (== mesh counts)
  uint64_t faces = 0;
  /// Largest cost of a collapse performed so far, in normalised coordinates (bbox centred, largest
  /// extent 1): the removed vertex's quadric (an area-weighted sum of squared distances) divided by
  /// the fourth root of its area; 0 on planar parts.
  double max_error = 0;
  uint64_t collapses = 0;               // performed from the input to this level
  SimplifyRejections rejections;        // cumulative, from the input to this level
  double seconds = 0;                   // since simplify_mesh started, snapshot included
  /// Pairs of faces that meet improperly, when a caller already searched (simplify_guarded);
  /// -1: not searched yet.
  int64_t intersecting_pairs = -1;
};

struct SimplifyResult {
  std::vector<SimplifyLevel> levels;  // one per target below the input's vertex count, descending
  SimplifyRejections rejections;      // over the whole run
  uint64_t collapses = 0;
  uint64_t passes = 0;                // pass mode: sweeps over the live vertices
  uint64_t parallel_passes = 0;       // pass mode: passes run chunk by chunk on all cores
  uint64_t serial_leftovers = 0;      //   and their candidates left to the serial sweep
  uint64_t evaluations = 0;           // best-collapse computations of a vertex
  uint64_t guarded_faces = 0;         // input faces options.watch flagged (and alive)
  double setup_seconds = 0;           // quadrics, adjacency and the initial queue
  double seconds = 0;
};

/// Simplifies `mesh` to each target of `options.targets`.
/// \pre the mesh is a clean manifold triangle mesh (possibly with boundaries): every edge has one
///      or two faces, every vertex one fan, consistent orientation, no repeated-index faces
///      (such faces are ignored). Vertices no face uses are dropped from every level.
/// \pre options.locked, when given, has one entry per vertex.
/// \throw std::length_error when the mesh has 2^32 vertices or corners or more.
/// Deterministic: the same input and options give identical arrays (ties broken by vertex ids).
SimplifyResult simplify_mesh(const IndexedMesh& mesh, const SimplifyOptions& options);

}  // namespace gravifix
