#pragma once
// Seeded injection of typical scan defects into a clean mesh, for tests and benchmarks: each defect
// is built at its own random interior site, far from the others and from any boundary or other
// irregularity, and the report says exactly what was added, changed and removed, and by how much
// each MeshDiagnosis count should move.
//
// Site rules (all decided on the mesh as given, before any change):
//   * the site vertex and every vertex within `min_hops_from_irregular` edges of it are regular:
//     finite, every incident edge has exactly two faces traversed in opposite directions, and the
//     incident faces form one closed fan (so no boundary, non-manifold or flipped region nearby);
//   * the faces around the vertices within 2 edges of the site are non-degenerate and their
//     normals are within `max_tilt_degrees` of the site normal (no crease: the local surface is a
//     graph over the site's tangent plane, which is what keeps the non-piercing kinds clear of it);
//   * sites are at least `min_spacing` apart (Euclidean) and at least `block_hops` edges apart.
// New geometry is sized by h, the mean length of the site's edges, and kept within about h of
// the site along the normal (so a wall much thinner than h could be reached: the scan sample's
// 7 mm wall is safe at every resolution it supports). New coordinates are rounded to float unless
// mesh.double_precision, so writing the mesh with float coordinates changes nothing; the exceptions
// are stored exactly: crack copies (bit copies of their originals) and the zero-area midpoint (exact
// in double, and a float too whenever its edge's ends are floats). New vertices
// copy a neighbour's colour and quality when the mesh has them; new faces get face_flags 0 when
// the mesh has face flags.
//
// Deterministic: the same mesh and options give the same result (own splitmix64 generator).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix::inject {

enum class DefectKind : uint8_t {
  crack,                // duplicated vertices along a crack (zero-width slit)
  duplicate_face,       // a face repeated with the same 3 indices (same or reversed winding)
  zero_area_face,       // three distinct, exactly collinear corners
  repeated_index_face,  // a face with a repeated index
  piercing_triangle,    // a triangle through the surface, sharing one vertex with it
  fin,                  // a third face on an interior edge
  bow_tie,              // a closed cone touching the surface at exactly one vertex
  floating_island,      // a few triangles disconnected from everything, hovering near the surface
  overlapping_layer,    // a near-coincident copy of a small patch, offset along the normal
  flipped_patch,        // a small disk of faces with reversed winding
  nan_vertex,           // a NaN vertex referenced by new faces
  out_of_range_index,   // a face with an index >= vertex_count()
  native_hole,          // the faces of a small disk removed, leaving one simple boundary loop
};
inline constexpr std::size_t kDefectKindCount = 13;

/// Every kind, in enum order.
const std::array<DefectKind, kDefectKindCount>& all_defect_kinds();
/// snake_case name, as in the enum.
const char* defect_kind_name(DefectKind kind);

struct InjectionOptions {
  uint64_t seed = 1;
  std::array<uint32_t, kDefectKindCount> counts{};  // defects wanted per kind; 0 = none
  double min_spacing = 0;               // between sites, mesh units; 0 = 6 x the mean edge length
  uint32_t min_hops_from_irregular = 4;  // regular ball around each site (see above)
  uint32_t block_hops = 8;              // sites at least this many edges apart
  double max_tilt_degrees = 30;         // flatness around each site (see above)
  // Native holes: drop the vertices the removed faces leave unused, renumbering the remaining
  // vertices (see InjectionReport::vertex_map). When false they stay, unreferenced.
  bool remove_orphaned_vertices = true;

  uint32_t& count(DefectKind k) { return counts[static_cast<std::size_t>(k)]; }
  uint32_t count(DefectKind k) const { return counts[static_cast<std::size_t>(k)]; }

  /// `n` defects of one kind and nothing else.
  static InjectionOptions only(DefectKind kind, uint32_t n = 1, uint64_t seed = 1);
  /// `n` defects of every kind.
  static InjectionOptions all(uint32_t n = 1, uint64_t seed = 1);
};

/// The change of each MeshDiagnosis count (diagnose.hpp, same names and definitions) that one
/// defect causes on its own. Exact for a defect isolated on a regular, closed neighbourhood, which
/// the site rules guarantee; summed over the report they give the whole change. The
/// out-of-range-index defect cannot be diagnosed in memory: its face is counted in
/// out_of_range_faces only, the other fields being the change once such faces are dropped.
struct ExpectedEffect {
  int64_t vertices = 0;
  int64_t faces = 0;
  int64_t shells = 0;
  int64_t boundary_edges = 0;
  int64_t boundary_loops = 0;
  int64_t nonmanifold_edges = 0;
  int64_t nonmanifold_vertices = 0;
  int64_t inconsistent_edges = 0;
  int64_t degenerate_faces = 0;
  int64_t repeated_index_faces = 0;
  int64_t duplicate_vertices = 0;
  int64_t duplicate_faces = 0;
  int64_t unreferenced_vertices = 0;
  int64_t invalid_vertices = 0;
  int64_t euler_characteristic = 0;
  int64_t out_of_range_faces = 0;       // faces with an index >= vertex_count()
  int64_t intersecting_defects = 0;     // 1 when the defect's faces cut through the surface

  ExpectedEffect& operator+=(const ExpectedEffect& o);
};

inline constexpr uint32_t kRemoved = UINT32_MAX;  // in face_map / vertex_map

struct InjectedDefect {
  DefectKind kind{};
  uint32_t variant = 0;          // kind-specific, see `description`
  std::string description;       // what exactly was done, human-readable
  uint32_t site_vertex = 0;      // ORIGINAL index of the vertex the defect is built at
  std::array<double, 3> center{};  // the site vertex's position
  double extent = 0;             // every vertex of the defect (new or original) is within this of center
  // Indices in the FINAL mesh:
  std::vector<uint32_t> added_faces;
  std::vector<uint32_t> changed_faces;  // original faces kept but with new indices or winding
  std::vector<uint32_t> added_vertices;
  // Indices in the ORIGINAL mesh:
  std::vector<uint32_t> removed_faces;
  std::vector<uint32_t> removed_vertices;
  // Sorted: the faces changed or removed, and every face around an original vertex the defect
  // uses, copies, or hovers over (the site vertex always; a layer's whole source patch).
  std::vector<uint32_t> original_faces;
  ExpectedEffect effect;
};

struct InjectionReport {
  std::vector<InjectedDefect> defects;  // in placement order (kinds in enum order)
  std::array<uint32_t, kDefectKindCount> requested{};
  std::array<uint32_t, kDefectKindCount> placed{};  // less than requested when no site was left
  double min_spacing = 0;               // the spacing actually used
  double mean_edge = 0;                 // of the original mesh
  std::size_t original_vertices = 0, original_faces = 0;
  // Original index -> final index, or kRemoved. Order-preserving: kept faces and vertices keep
  // their relative order, new ones are appended after them.
  std::vector<uint32_t> face_map;
  std::vector<uint32_t> vertex_map;

  uint32_t placed_count(DefectKind k) const { return placed[static_cast<std::size_t>(k)]; }
  bool all_placed() const { return placed == requested; }
  ExpectedEffect total_effect() const;
};

/// Injects the requested defects into `mesh` in place and reports them.
///
/// Consumers beware: an out_of_range_index defect leaves a face whose index is >= the vertex
/// count (variant 0: exactly vertex_count(), variant 1: UINT32_MAX, i.e. a PLY index of -1 read as
/// uint32). The PLY reader drops such faces, but this in-memory mesh holds it, so anything given
/// this mesh (diagnose_mesh included) must check indices first, or drop such faces (see
/// drop_out_of_range_faces).
InjectionReport inject_defects(IndexedMesh& mesh, const InjectionOptions& options);

/// Marks (1) each ORIGINAL face that lies within `radius` of a defect: listed in its
/// original_faces, or whose closest point is within extent + radius of its center.
std::vector<uint8_t> near_defect_faces(const IndexedMesh& original, const InjectionReport& report,
                                       double radius);

/// Removes faces with an index >= vertex_count() (as the PLY reader does); returns how many.
std::size_t drop_out_of_range_faces(IndexedMesh& mesh);

}  // namespace gravifix::inject
