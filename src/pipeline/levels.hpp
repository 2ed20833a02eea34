#pragma once
// Finishing the levels of a (guarded) collapse sequence: the clean checks on each snapshot, a
// repair with the clean loop when a collapse broke something (no refinement, so every vertex
// stays an original one), the coarser levels made again from a repaired one, the error against
// the full-resolution mesh, and the atomic write with `int orig_index`. One level loop
// (make_levels) for `simplify`, `run` and the library, so all write identical levels.
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "mesh/status_string.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/guarded_simplify.hpp"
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
  CompareSeconds compare_parts;            // when measured here against a SurfaceComparer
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

/// After finish_level repaired levels[k], the coarser levels of the same collapse sequence may
/// hold vertices the repair removed: they are made again from the repaired level (one sequence,
/// `options` with its targets replaced), so every level stays nested in the next finer one. A
/// target the repaired level is already at or below becomes a copy of it (not reached).
void remake_levels_below(std::vector<SimplifyLevel>& levels, std::size_t k, const SimplifyOptions& options);

/// Where make_levels writes: folder/stem_1M.ply and so on; an empty stem writes no file.
struct LevelOutput {
  std::string folder, stem;
  std::string source_name;                           // named in each file's comment
  const std::vector<uint32_t>* index_map = nullptr;  // as finish_level's
  std::string path(uint64_t target) const;
};

/// Called before level i is finished, and after with its outcome.
struct LevelHooks {
  std::function<void(std::size_t)> before;
  std::function<void(std::size_t, const LevelOutcome&)> after;
};

/// Every level of `result` in order through finish_level (measured against `reference` when
/// given), the coarser ones made again after a repair (remake_levels_below with `options`): the
/// level loop of `run`, `simplify` and the library's simplify.
std::vector<LevelOutcome> make_levels(SimplifyResult& result, const SimplifyOptions& options, const LevelOutput& out,
                                      const SurfaceComparer* reference, const LevelHooks& hooks = {});

}  // namespace gravifix
