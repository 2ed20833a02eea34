#pragma once
/// \file gravifix/clean.hpp
/// The automatic repair (`gravifix clean`, docs/clean.md): weld, topology repair, keep the one
/// meaningful piece, keep native holes, remove degenerate and self-intersecting faces and fill
/// only the holes cleaning opened; the result is verified with the diagnostics.
#include <cstdint>
#include <string>
#include <vector>

#include "mesh.hpp"
#include "progress.hpp"

namespace gravifix::api {

struct CleanOptions {
  uint32_t max_iterations = 10;       // of the degenerate / intersection / fill loop
  /// Components whose boundaries come within this many median edge lengths of the kept
  /// component's boundary are joined to it.
  double join_tolerance_edges = 0.25;
  /// Refine filled patches to the surrounding edge length (new vertices get the loop's colour).
  bool refine = true;
};

struct CleanResult {
  /// `filled` set on faces made by hole filling. An input vertex keeps its quality and
  /// vertex_properties, an input face its face_properties; what cleaning made follows
  /// docs/attributes.md (face properties 0, vertex properties the hole's rule).
  Mesh mesh;
  bool success = false;               // every verification check passed
  std::vector<std::string> remaining; // what still fails, "check=count" each (empty on success)
  /// Per output vertex: its index in the input mesh, or 0xFFFFFFFF for a vertex made by filling.
  std::vector<uint32_t> original_vertex;
  std::string status;                 // the status string (docs/status-string.md)
  std::string log;                    // the text log `gravifix clean` writes
  std::string log_json;               // the same as JSON
};

/// Cleans `mesh` (pass it with std::move to avoid a copy). Bad geometry never throws: what
/// cannot be fixed is in `remaining` and success is false.
/// \throw InputError (no faces, or no face with three finite corners), std::invalid_argument (a
///        face index out of range, arrays of inconsistent sizes, a property block that does not fit
///        the mesh), Cancelled.
CleanResult clean(Mesh mesh, const CleanOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace gravifix::api
