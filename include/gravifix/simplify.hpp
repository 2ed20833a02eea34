#pragma once
/// \file gravifix/simplify.hpp
/// Nested levels by QEM half-edge collapse (`gravifix simplify`): every level vertex is an input
/// vertex (position and colour exact), every coarser level's vertices are in each finer level, and
/// each level is checked (manifold, no self-intersection) and repaired where a collapse broke
/// something. The levels are the ones `gravifix simplify` writes for the same mesh, bit for bit.
#include <cstdint>
#include <string>
#include <vector>

#include "mesh.hpp"
#include "progress.hpp"

namespace gravifix::api {

struct SimplifyOptions {
  /// Vertex counts of the levels, any order; targets at or above the input's count are skipped.
  std::vector<uint64_t> targets = {1000000, 100000, 50000};
  /// Measure each level's distance to the input (Hausdorff and mean, % of its diagonal).
  bool measure_error = true;
};

struct Level {
  uint64_t target = 0;
  std::string name;                   // "100K", as in the file names `simplify` writes
  bool reached = false;               // false: no valid collapse was left above the target
  /// Its vertices' quality and vertex_properties are their input vertices' (bit for bit); a face's
  /// face_properties are its input face's while its corners are that face's, else 0s.
  Mesh mesh;
  std::vector<uint32_t> orig_index;   // per level vertex: its index in the input mesh
  bool repaired = false;              // a collapse broke a check and the level was repaired
  bool clean = true;                  // the level passes every check (after any repair)
  double max_error_percent = -1;      // symmetric Hausdorff, % of the input's diagonal (-1: not measured)
  double mean_error_percent = -1;     // larger of the two mean distances, %
  std::string log_line;               // the line `gravifix simplify` logs for it
};

/// Simplifies `mesh`, which should be clean (the output of clean): on other input each level is
/// still repaired, but measures against the defects too. Levels come finest first.
/// \throw std::invalid_argument (no faces, an index out of range, a NaN/Inf coordinate, a target
///        of 0, arrays of inconsistent sizes), std::length_error (2^32 vertices or more), Cancelled.
std::vector<Level> simplify(Mesh mesh, const SimplifyOptions& options = {},
                            const ProgressCallback& progress = {});

}  // namespace gravifix::api
