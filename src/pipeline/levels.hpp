#pragma once
// Finishing one simplification level: the clean checks on the snapshot, a repair with the clean
// loop when a collapse broke something (no refinement, so every vertex stays an original one), the
// error against the full-resolution mesh, and the atomic write with `int orig_index`.
// Shared by `simplify` and `run`, so both write identical levels.
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "mesh/status_string.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/qem_simplify.hpp"

namespace gravifix {

/// 1000000 -> "1M", 100000 -> "100K", 12345 -> "12345".
std::string level_name(uint64_t target);

struct LevelOutcome {
  std::string name;                  // "100K"
  std::string path;                  // written file
  uint64_t vertices = 0, faces = 0;
  bool reached = false;
  uint64_t intersecting_pairs_found = 0;   // by the check, before any repair
  uint64_t nonmanifold_found = 0;          // edges + vertices, before any repair
  bool repaired = false;
  bool clean = true;                       // the level passes every check (after the repair)
  double max_error_percent = 0;            // symmetric Hausdorff to the reference, % of its diagonal
  double mean_error_percent = 0;           // larger of the two mean distances, %
  double check_seconds = 0, compare_seconds = 0, write_seconds = 0;
  SimplifyRejections rejections;
  StatusField status;                      // the level's status-string field (set with the error)
  std::string log_line() const;
  void set_error(double max_percent, double mean_percent);
};

/// Checks and, when needed, repairs `level` in place (its original_index follows the repair),
/// writes it to `path` with `orig_index` = index in the clean mesh (`index_map`, when given, maps
/// the level's original_index values to those indices), and, when `reference` is given, measures
/// its error against it (else the caller measures and calls set_error). An empty `path` writes
/// nothing (the library's simplify returns the levels instead).
LevelOutcome finish_level(const SurfaceComparer* reference, SimplifyLevel& level, const std::string& path,
                          const std::string& source_name, const std::vector<uint32_t>* index_map = nullptr);

/// The levels of `mesh` (simplify_mesh with `options`), each searched for self-intersections.
/// Where a level has some, the whole collapse sequence runs again with SimplifyOptions::watch
/// flagging the input faces around them, so the collapses there are tested exactly and the ones
/// that would cut through a nearby part are rejected; the regions of any crossings left are
/// added and it runs again, at most kGuardRounds times. A mesh whose first run makes no crossing
/// costs the search only, which finish_level then skips (the levels carry their pair counts).
/// No rerun when the crossings outnumber the levels' faces (a soup: watching it is slow and
/// cannot make it clean).
/// `log`, when given, gets one line per run that found crossings.
constexpr int kGuardRounds = 3;
SimplifyResult simplify_levels(const IndexedMesh& mesh, const SimplifyOptions& options, std::ostream* log = nullptr);

/// After finish_level repaired levels[k], the coarser levels of the same collapse sequence may
/// hold vertices the repair removed: they are made again from the repaired level (one sequence,
/// `options` with its targets replaced), so every level stays nested in the next finer one. A
/// target the repaired level is already at or below becomes a copy of it (not reached).
void remake_levels_below(std::vector<SimplifyLevel>& levels, std::size_t k, const SimplifyOptions& options);

}  // namespace gravifix
