#pragma once
/// \file gravifix/diagnose.hpp
/// Topology and geometry counts of a mesh, as `gravifix diagnose` reports them (docs/cli.md has
/// the meaning of every count).
#include <cstdint>
#include <string>

#include "io.hpp"
#include "mesh.hpp"
#include "progress.hpp"

namespace gravifix::api {

struct DiagnoseOptions {
  /// Also find the face pairs that meet other than at a shared vertex or edge (exact; slower).
  bool intersections = false;
};

struct Diagnosis {
  uint64_t vertices = 0, faces = 0;
  uint64_t shells = 0;                // connected components of faces through shared vertices
  uint64_t welded_shells = 0;         // the same once identical coordinates are one vertex
  uint64_t boundary_edges = 0, boundary_loops = 0;
  uint64_t nonmanifold_edges = 0, nonmanifold_vertices = 0;
  uint64_t inconsistent_edges = 0;    // two-face edges traversed in the same direction by both
  uint64_t degenerate_faces = 0;      // repeated index or exactly collinear corners
  uint64_t duplicate_vertices = 0, duplicate_faces = 0;
  uint64_t unreferenced_vertices = 0, invalid_vertices = 0;
  int64_t euler_characteristic = 0;
  double area = 0;                    // in squared scan units
  double bbox_diagonal = 0;           // in scan units, of the finite vertices
  int64_t intersecting_pairs = -1;    // -1: not searched (DiagnoseOptions::intersections off)
  /// The file's part (diagnose(path) only): counts the header declares, and what the reader dropped.
  uint64_t header_vertices = 0, header_faces = 0;
  bool point_cloud = false;           // no face element, or zero faces
  bool has_colors = false;
  ReadReport read;
  /// Anything `clean` would change (see docs/cli.md, needs_cleaning).
  bool needs_cleaning = false;
  double seconds = 0;
};

/// Diagnoses a PLY file. \throw PlyError, IoError as read_ply.
Diagnosis diagnose(const std::string& path, const DiagnoseOptions& options = {},
                   const ProgressCallback& progress = {});

/// Diagnoses a mesh in memory. \throw std::invalid_argument when a face index is out of range.
Diagnosis diagnose(Mesh mesh, const DiagnoseOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace gravifix::api
