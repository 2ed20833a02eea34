#pragma once
// One scan's full diagnosis: header facts, reader counts, mesh counts, optional self-intersections,
// with the time of every step. Shared by `diagnose` and (later) `batch`.
#include <string>
#include <vector>

#include "../stream/ply_reader.hpp"
#include "diagnose.hpp"

namespace gravifix {

struct DiagnoseOptions {
  bool intersections = false;  // run the exact self-intersection search (slower)
  ReadOptions read;
};

struct FileDiagnosis {
  std::string path;
  PlyFormat format = PlyFormat::ascii;
  uint64_t header_vertices = 0;      // as declared by the header
  uint64_t header_faces = 0;         // as declared (0 when there is no face element)
  bool has_colors = false;
  bool has_normals = false;
  bool point_cloud = false;          // no face element, or zero faces
  bool double_precision = false;
  std::vector<std::string> other_vertex_properties;  // beyond x y z, normals, colour, quality
  std::vector<std::string> other_elements;            // beyond vertex and face
  ReadStats read;
  MeshDiagnosis mesh;
  uint64_t far_vertices = 0;          // outside the robust extent of the rest (mesh/vertex_extent.hpp)
  bool vertex_records_misread = false;  // too many far vertices for a scan: the search below is skipped
  std::string misread_note;           // what misread_message says, when misread
  bool intersections_checked = false;
  uint64_t intersecting_pairs = 0;
  uint64_t intersection_candidates = 0;
  /// The search stopped at its cap (intersection_candidate_cap): more than `intersection_cap`
  /// pairs of faces overlap, a triangle soup rather than a surface; intersecting_pairs is then
  /// not counted (0), intersection_candidates is the cap + 1.
  bool intersections_capped = false;
  uint64_t intersection_cap = 0;
  std::vector<StepTiming> timings;

  /// Anything that `clean` would change: non-manifold elements, degenerate or duplicate elements,
  /// unreferenced or invalid vertices, dropped faces, several shells, inconsistent orientation,
  /// self-intersections (when checked, or when the search stopped at its cap).
  bool needs_cleaning() const;
  double total_seconds() const;
};

/// Reads and diagnoses `path`. Throws PlyError / IoError for a file that cannot be read.
FileDiagnosis diagnose_file(const std::string& path, const DiagnoseOptions& options = {});

}  // namespace gravifix
