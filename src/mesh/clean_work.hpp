#pragma once
// Internal state of the cleaning pipeline, shared by its stage files (not a public API).
// Deletions only mark faces dead; one compaction at the end renumbers, and its remap table is the
// provenance of every output vertex (style: mark, then compact).
#include <algorithm>
#include <cstdint>
#include <functional>
#include <unordered_set>
#include <vector>

#include "clean.hpp"
#include "edge_map.hpp"
#include "vertex_fans.hpp"

namespace gravifix::clean_detail {

struct Work {
  std::vector<double> P;         // xyz per vertex; vertices are never deleted before compaction
  std::vector<uint8_t> C;        // rgba per vertex, or empty
  std::vector<float> Q;          // quality per vertex, or empty
  /// Vertex attributes (IndexedMesh::attributes), when the input has them: an input vertex's are
  /// the input's, item input_of[origin] of `input_attributes` (they are not copied into the work
  /// state); a vertex cleaning made has its own item in `made`, at made_slot[v].
  const PropertyBlock* input_attributes = nullptr;
  const std::vector<uint32_t>* input_of = nullptr;
  PropertyBlock made;
  std::vector<uint32_t> made_slot;
  std::vector<uint32_t> origin;  // input index of each vertex (copies made by splits share it)
  std::vector<uint32_t> base;    // welded vertex each vertex stands for (a split copy: its source's)
  std::vector<uint32_t> T;       // 3 per face
  std::vector<uint8_t> alive;    // per face: 0 once removed
  std::vector<uint8_t> filled;   // per face: 1 when made by hole filling
  std::vector<uint8_t> frozen;   // per input face, or empty: never removed, flipped or re-pointed
  bool keep_all = false;         // CleanOptions::keep_all_components
  bool defer_blocked = false;    // CleanOptions::defer_blocked_defects
  std::vector<uint8_t> deferred; // per face, or empty: met a frozen face in a defect, left for the band
  /// Native boundary half-edges, keyed (from << 32) | to in the direction of the face that had them.
  std::unordered_set<uint64_t> native;
  /// Undirected boundary edges of the welded input (edge_key of base ids): candidates for native.
  std::unordered_set<uint64_t> input_boundary;
  /// Boundary half-edges exposed by widening a native hole (at a pinch vertex, or where faces on
  /// its rim were dropped at non-manifold edges): also native. Keyed by the ends' base vertices,
  /// so a later vertex split does not lose them.
  std::unordered_set<uint64_t> pinch_exposed;
  /// Faces removed to widen a native hole at a pinch.
  std::vector<uint32_t> pinch_removed;
  /// The result is written with float coordinates: new vertices are rounded to float when made,
  /// so every check sees the geometry the file will hold (a patch vertex rounded only on
  /// writing made intersections the in-memory verification never saw).
  bool float_positions = false;
  /// Native half-edges that went with a component dropped during the loop: lost, and reported so.
  uint64_t native_lost = 0;
  /// Faces whose corners were re-pointed (vertex splits, snapping) after the input's
  /// self-intersection search: only pairs with such a face can have changed since.
  std::vector<uint8_t> touched;
  /// The input's intersecting pairs (face ids are the same: stage 1 keeps the input's face order
  /// minus out-of-range faces); the first iteration re-decides them instead of searching again.
  std::vector<std::pair<uint32_t, uint32_t>> input_pairs;
  bool have_input_pairs = false;
  /// Fills input_pairs (the search runs beside stages 1-4): the loop calls it when it needs them.
  std::function<void()> await_input_pairs;
  void touch(std::size_t f) {
    if (touched.size() < nf()) touched.resize(nf(), 0);
    touched[f] = 1;
  }

  std::size_t nv() const { return P.size() / 3; }
  std::size_t nf() const { return T.size() / 3; }
  const double* pos(uint32_t v) const { return &P[3 * std::size_t(v)]; }

  uint32_t copy_vertex(uint32_t v) {
    const uint32_t id = static_cast<uint32_t>(nv());
    for (int c = 0; c < 3; ++c) P.push_back(P[3 * std::size_t(v) + c]);
    if (!C.empty())
      for (int c = 0; c < 4; ++c) C.push_back(C[4 * std::size_t(v) + c]);
    if (!Q.empty()) Q.push_back(Q[v]);
    if (input_attributes && origin[v] == kNoVertex) slot(id) = slot(v);
    origin.push_back(origin[v]);
    base.push_back(base[v]);
    return id;
  }
  /// A vertex that no input vertex stands for (inside a refined patch); `attributes`: its
  /// attribute bytes when the input has attributes.
  uint32_t add_vertex(const double* p, const uint8_t* rgba, float quality, const uint8_t* attributes = nullptr) {
    const uint32_t id = static_cast<uint32_t>(nv());
    for (int c = 0; c < 3; ++c) P.push_back(float_positions ? double(static_cast<float>(p[c])) : p[c]);
    if (!C.empty()) C.insert(C.end(), rgba, rgba + 4);
    if (!Q.empty()) Q.push_back(quality);
    if (input_attributes) {
      slot(id) = static_cast<uint32_t>(made.items());
      if (attributes) made.bytes.insert(made.bytes.end(), attributes, attributes + made.stride);
      else made.bytes.resize(made.bytes.size() + made.stride, 0);
    }
    origin.push_back(kNoVertex);
    base.push_back(id);
    return id;
  }
  uint32_t& slot(uint32_t v) {
    if (v >= made_slot.size()) made_slot.resize(std::size_t(v) + 1, kNoVertex);
    return made_slot[v];
  }
  /// Vertex v's attribute bytes (input_attributes set).
  const uint8_t* attributes_of(uint32_t v) const {
    return origin[v] != kNoVertex ? input_attributes->of((*input_of)[origin[v]]) : made.of(made_slot[v]);
  }
  /// An upper bound of every alive face's largest box extent once known (< 0: not computed yet);
  /// faces added later raise it, removed ones leave it.
  double face_extent_bound = -1;
  double face_extent(std::size_t f) const {
    double e = 0;
    for (int c = 0; c < 3; ++c) {
      const double x = pos(T[3 * f])[c], y = pos(T[3 * f + 1])[c], z = pos(T[3 * f + 2])[c];
      e = std::max(e, std::max({x, y, z}) - std::min({x, y, z}));
    }
    return e;
  }
  void add_face(uint32_t a, uint32_t b, uint32_t c, bool is_fill) {
    T.push_back(a);
    T.push_back(b);
    T.push_back(c);
    alive.push_back(1);
    filled.push_back(is_fill ? 1 : 0);
    if (face_extent_bound >= 0) face_extent_bound = std::max(face_extent_bound, face_extent(nf() - 1));
  }
  void kill(std::size_t f) { alive[f] = 0; }
  bool is_frozen(std::size_t f) const { return f < frozen.size() && frozen[f]; }
  void defer(std::size_t f) {
    if (deferred.size() < nf()) deferred.resize(nf(), 0);
    deferred[f] = 1;
  }
  uint64_t alive_faces() const {
    uint64_t n = 0;
    for (uint8_t a : alive) n += a;
    return n;
  }
};

inline uint64_t directed_key(uint32_t from, uint32_t to) { return (uint64_t(from) << 32) | to; }

/// What a loop iteration after the first re-checks: the vertices whose faces changed since the
/// last complete check (the corners of removed, added and re-pointed faces, and the vertices of
/// holes left open). Every defect such an iteration can find has a corner there, and a structure
/// built from the alive faces with a corner at a scope vertex (faces()) is exact at those
/// vertices: all their faces are in it. An empty scope stands for the whole mesh.
struct Scope {
  std::vector<uint8_t> vertex;  // per vertex, grown on demand
  bool all = true;
  static Scope none() {
    Scope s;
    s.all = false;
    return s;
  }
  bool has(uint32_t v) const { return all || (v < vertex.size() && vertex[v]); }
  void mark(uint32_t v) {
    if (all) return;
    if (v >= vertex.size()) vertex.resize(std::size_t(v) + 1, 0);
    vertex[v] = 1;
  }
  void mark_face(const Work& w, std::size_t f) {
    for (int k = 0; k < 3; ++k) mark(w.T[3 * f + k]);
  }
  /// Per face: alive and (all, or a corner in the scope). The whole-mesh scope gives w.alive.
  std::vector<uint8_t> faces(const Work& w) const;
};

// Stage functions, in pipeline order (clean_stages.cpp and clean_loop.cpp).
/// `edges_out`: the edge map it built (of the faces alive before it dropped those at NaN
/// vertices), for repair_topology.
void load_and_weld(const IndexedMesh& in, Work& w, CleanLog& log, EdgeMap* edges_out = nullptr);
/// `alive_edges`: an edge map of the alive faces' vertices as they are (it may list faces that
/// died since); used and updated instead of building one.
void repair_topology(Work& w, CleanLog& log, EdgeMap* alive_edges = nullptr);
void select_component(Work& w, const CleanOptions& opt, CleanLog& log);
void resolve_pinches(Work& w, CleanLog& log);
/// `edges_out`: the alive faces' edge map it built, for the loop.
void tag_native_boundaries(Work& w, CleanLog& log, EdgeMap* edges_out = nullptr);
/// `alive_edges`: as repair_topology's, used by the first iteration when no face was re-pointed.
void run_clean_loop(Work& w, const CleanOptions& opt, CleanLog& log, EdgeMap* alive_edges = nullptr);
/// Drops faces outside the largest component by area (appending them to `removed` when given)
/// and forgets native edges whose vertices no longer have faces.
void keep_largest_component(Work& w, std::vector<RemovedComponent>* removed);

/// Corners at non-manifold vertices (more than one fan) of the alive faces, as vertex_fans gives
/// them (vertex_fans.hpp). With a scope: only its vertices are looked at.
std::vector<FanCorner> nonmanifold_fans(const Work& w, const Scope* scope = nullptr);
/// Corners [begin, end) of nonmanifold_fans' output forming one fan of `vertex`.
struct FanRange {
  uint32_t vertex;
  std::size_t begin, end;
};
/// Every fan but the largest (most corners; ties: the first) of each non-manifold vertex. With
/// `frozen_of`: at a vertex where one fan holds a frozen face of it, every fan but that one; where
/// two or more do, none.
std::vector<FanRange> minor_fans(const std::vector<FanCorner>& fans, const Work* frozen_of = nullptr);

/// Marks `seeds` and two vertex rings around them deferred (frozen faces excepted): a defect left
/// whole for the pass that may change the frozen faces it touches (the border band).
void defer_with_rings(Work& w, std::vector<uint32_t> seeds);

/// Unit normal of face f (zero vector when degenerate).
void face_normal(const Work& w, std::size_t f, double n[3]);
/// Drops, on every edge with more than two alive faces, all faces but the pair that best continues
/// the surface. Returns the number of faces dropped. With a scope: only edges with an end in it.
/// `alive_edges`: the alive faces' edge map when the caller has it (no scope only). `by_sheets`:
/// pairs on larger sheets win before flatter ones (stage 2 only: sheets are counted over the
/// whole mesh, and the loop's local rechecks must decide as its whole-mesh ones do).
uint64_t resolve_nonmanifold_edges(Work& w, std::vector<uint32_t>* dropped = nullptr, const Scope* scope = nullptr,
                                   const EdgeMap* alive_edges = nullptr, bool by_sheets = false);
/// Groups (ascending ids) of referenced vertices with identical coordinates.
std::vector<std::vector<uint32_t>> coincident_groups(const Work& w);

}  // namespace gravifix::clean_detail
