#pragma once
// The automatic cleaning pipeline (MeshFix's loop, Attene 2010, changed to keep native holes):
//   weld -> topology -> components -> tag native boundaries -> loop {degenerate, intersections,
//   fill created holes} -> compact -> verify.
// The result is verified by the same diagnostics as `diagnose --intersections`, not assumed.
#include <cstdint>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"
#include "diagnose.hpp"
#include "hole_fill.hpp"
#include "patch_refine.hpp"

namespace gravifix {

struct CleanOptions {
  uint32_t max_iterations = 10;  // of the degenerate / intersection / fill loop
  /// Components whose boundary vertices come within this many median edge lengths of the kept
  /// component's boundary are joined to it by snapping those vertices together.
  double join_tolerance_edges = 0.25;
  HoleFillOptions fill;
  /// Refine each patch so its edge lengths match the surrounding mesh (Liepa 2003); new vertices
  /// get the average colour of the hole's loop.
  bool refine = true;
  PatchRefineOptions refine_options;
  /// Cluster mode (`run` on a scan split into clusters): one flag per input face. A frozen face is
  /// never removed, flipped or re-pointed; a defect that only frozen faces could resolve is left
  /// for the border band pass. Null: nothing is frozen.
  const std::vector<uint8_t>* frozen_faces = nullptr;
  /// With frozen faces: a defect whose removal would reach a frozen face is left whole (flagged in
  /// CleanResult::face_deferred) for a later pass that may change those faces. Off: the free part
  /// is removed and the frozen part stays (the last pass, the border band, does this).
  bool defer_blocked_defects = false;
  /// Keep every component and join none (a cluster's pieces may connect in another cluster).
  bool keep_all_components = false;
  /// The input's self-intersecting face pairs when the caller has them already (a cluster counts
  /// them for its diagnosis); null: clean searches for them.
  const std::vector<std::pair<uint32_t, uint32_t>>* input_pairs = nullptr;
  /// Diagnose the input and verify the result. Off for clusters: the stitched result is verified.
  bool verify = true;
  /// Loop iterations after the first re-check only where the previous one changed the mesh
  /// (same result as re-checking everything; off is for tests that show that).
  bool local_rechecks = true;
  /// The result in the canonical numbering (vertices along the Morton curve, faces sorted by
  /// their corners) instead of the input's order. `run`'s clusters set it: the clean file lists a
  /// cell's faces in this order, so its vertices, numbered by first use, follow space within the
  /// cell whatever order the input file had (a shuffled file's cells would list them at random).
  bool keep_canonical_order = false;
};

struct RemovedComponent {
  uint64_t faces = 0;
  double area = 0;
};

struct CleanIteration {
  uint32_t index = 0;
  uint64_t degenerate_faces = 0;       // found (zero area / repeated index)
  uint64_t topology_defects = 0;       // non-manifold edges/vertices and coincident vertices found
  uint64_t intersecting_pairs = 0;     // found
  uint64_t faces_removed = 0;          // around the defects above
  uint64_t holes_filled = 0;           // created holes closed
  uint64_t faces_added = 0;
  uint64_t vertices_added = 0;         // inside refined patches
  /// Faces of the previous iteration's fill removed again: its patches met the surface in more
  /// pairs than the defects they replaced, so the loop undid that fill and stopped.
  uint64_t faces_undone = 0;
  double seconds = 0;

  /// Adds another part's counts and seconds of the same iteration (`index` stays).
  CleanIteration& operator+=(const CleanIteration& b) {
    degenerate_faces += b.degenerate_faces;
    topology_defects += b.topology_defects;
    intersecting_pairs += b.intersecting_pairs;
    faces_removed += b.faces_removed;
    holes_filled += b.holes_filled;
    faces_added += b.faces_added;
    faces_undone += b.faces_undone;
    vertices_added += b.vertices_added;
    seconds += b.seconds;
    return *this;
  }
};

struct CleanLog {
  // input
  MeshDiagnosis input;
  uint64_t input_intersecting_pairs = 0;
  // 1. load and weld
  uint64_t invalid_vertices_dropped = 0;   // NaN/Inf vertices
  uint64_t invalid_faces_dropped = 0;      // faces using them or out-of-range indices
  uint64_t vertices_welded = 0;            // merged into an identical earlier vertex
  uint64_t repeated_index_faces_dropped = 0;
  uint64_t duplicate_faces_dropped = 0;
  // 2. topology
  uint64_t nonmanifold_edge_faces_dropped = 0;
  uint64_t rim_edges_made_native = 0;     // edges they opened on a native hole's rim (widening it)
  uint64_t nonmanifold_vertices_split = 0;  // extra vertex copies made, one per extra fan
  uint64_t faces_flipped = 0;
  uint64_t nonorientable_faces_dropped = 0;
  // 3. components
  uint64_t components_in = 0;
  uint64_t components_joined = 0;
  uint64_t vertices_snapped = 0;
  double join_tolerance = 0;  // absolute, = join_tolerance_edges * median edge length
  double median_edge_length = 0;
  std::vector<RemovedComponent> removed_components;
  uint64_t pinch_vertices = 0;          // vertices where a surface touched itself at one point
  uint64_t pinch_faces_removed = 0;     // faces of the smaller fans there (widening a native hole)
  // 4. native boundaries
  uint64_t native_boundary_edges = 0;
  uint64_t native_boundary_loops = 0;
  // 5. loop
  std::vector<CleanIteration> iterations;
  uint64_t created_holes_filled = 0;
  uint64_t filled_faces = 0;
  uint64_t filled_vertices = 0;  // vertices added inside patches by refinement
  // verification of the output
  MeshDiagnosis output;
  uint64_t output_intersecting_pairs = 0;
  uint64_t native_edges_missing = 0;       // native boundary edges that are no longer boundary edges
  uint64_t open_created_edges = 0;         // boundary edges of the output that are not native (unfilled)
  uint64_t unreferenced_vertices_dropped = 0;
  bool success = false;
  std::vector<std::string> remaining;      // what the verification still found, one item each
  std::vector<StepTiming> timings;
};

/// Adds what a part of a mesh's clean removed, changed and filled (the counts of steps 1-2 that
/// are per face or vertex, the pinches, the created holes and each iteration's counts): the sum
/// over the clusters and the band of a split run. The input, the components, the natives and
/// the verification are the whole mesh's, joined by the caller.
inline void add_clean_counts(CleanLog& total, const CleanLog& c) {
  total.repeated_index_faces_dropped += c.repeated_index_faces_dropped;
  total.duplicate_faces_dropped += c.duplicate_faces_dropped;
  total.nonmanifold_edge_faces_dropped += c.nonmanifold_edge_faces_dropped;
  total.rim_edges_made_native += c.rim_edges_made_native;
  total.nonmanifold_vertices_split += c.nonmanifold_vertices_split;
  total.faces_flipped += c.faces_flipped;
  total.nonorientable_faces_dropped += c.nonorientable_faces_dropped;
  total.pinch_vertices += c.pinch_vertices;
  total.pinch_faces_removed += c.pinch_faces_removed;
  total.created_holes_filled += c.created_holes_filled;
  total.filled_faces += c.filled_faces;
  total.filled_vertices += c.filled_vertices;
  for (const CleanIteration& it : c.iterations) {
    if (total.iterations.size() < it.index) total.iterations.resize(it.index);
    CleanIteration& t = total.iterations[it.index - 1];
    t.index = it.index;
    t += it;
  }
}

struct CleanResult {
  IndexedMesh mesh;  // face_flags: bit 0 set on faces made by hole filling
  std::vector<uint32_t> original_vertex;  // input index of every output vertex (kNoVertex: new)
  std::vector<uint32_t> original_face;    // input index of every output face (kNoVertex: new)
  /// Per output face, with frozen faces only: 1 when the face met a frozen face in a defect and
  /// was left as it is for the pass that can change both (the border band).
  std::vector<uint8_t> face_deferred;
  /// The native boundary half-edges (from, to) in output vertex ids, where both ends survive.
  std::vector<std::pair<uint32_t, uint32_t>> native_edges;
  /// Those of native_edges that were exposed by widening a native hole at a pinch (the others
  /// were boundary edges of the input), sorted.
  std::vector<std::pair<uint32_t, uint32_t>> native_exposed;
  /// Input faces removed to widen a native hole at a pinch (their native edges went with them).
  std::vector<uint32_t> pinch_removed_faces;
  CleanLog log;
};

/// What a clean result still fails, one "check=count" item each (empty: every check passed).
std::vector<std::string> remaining_checks(const MeshDiagnosis& output, uint64_t intersecting_pairs,
                                          uint64_t native_edges_missing, uint64_t open_created_edges);
/// Boundary edges of a result that are not native: the output's boundary edges minus the native
/// edges still on the boundary (each of which is one of them).
uint64_t open_created_edges(uint64_t boundary_edges, uint64_t native_edges, uint64_t native_edges_missing);

/// Cleans `input` (which may contain out-of-range indices and NaN vertices). Never throws on bad
/// geometry: what cannot be fixed within the iterations is listed in log.remaining and
/// log.success is false. The one exception is a triangle soup: when more face pairs overlap than
/// intersection_candidate_cap (and options.input_pairs is not given) it throws FaceSoupError
/// rather than decide them all.
CleanResult clean_mesh(const IndexedMesh& input, const CleanOptions& options = {});

}  // namespace gravifix
