#pragma once
// `gravifix run`: diagnose -> clean -> simplify -> report for a scan of any size, in memory bounded
// by a budget. The input is memory-mapped and split into spatial clusters (kd cells over vertex
// positions, halo of ghost faces); each cluster is cleaned and pre-simplified in parallel with its
// border locked; the border band is cleaned on its own; the clean mesh is streamed out; one global
// QEM pass on the stitched pre-simplified mesh makes the levels. A scan that fits one cluster takes
// the same path with a single cluster and an empty band. See docs/run.md.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mesh/clean.hpp"

namespace gravifix {

struct RunProgress {
  std::string stage;             // "partition", "clusters", "band", "write clean", "simplify", ...
  uint64_t done = 0, total = 0;  // clusters (or other units) of the stage
  double elapsed_seconds = 0;
  double eta_seconds = -1;       // estimated time left for the whole run, -1 when unknown
};

struct RunOptions {
  std::string out_dir;
  /// Peak memory the run plans for (bytes). Cluster size and the clusters in flight follow it.
  uint64_t memory_budget = uint64_t(768) << 20;
  unsigned threads = 0;  // 0: every core
  std::vector<uint64_t> targets = {1000000, 100000, 50000};
  uint64_t min_vertices = 50000;  // no level is made for a clean mesh under this many vertices
  /// Faces per cluster; 0 chooses it from the budget. Small values force many cell walls (tests).
  uint64_t cluster_faces = 0;
  uint32_t max_iterations = 10;
  bool measure_error = true;     // each level's distance to the clean mesh
  bool recompute_normals = false;  // nx ny nz of the clean mesh and the levels: their own area-weighted normals
  std::string temp_dir;          // for chunk files; empty: the output folder
  /// For an STL or OBJ input: the binary PLY it was already converted to (`batch`: by its
  /// diagnose child), read instead of converting it again; left in place. Empty: converted here.
  std::string converted_input;
  std::function<void(const RunProgress&)> progress;
};

struct RunResult {
  std::string status;            // the GFX1 status string (clean fields + level fields)
  bool clean_ok = false;         // the clean mesh passed every check
  bool levels_ok = true;         // every level passed its checks (after repair)
  std::string clean_path;
  std::vector<std::string> level_paths;
  std::string log_text;          // for people
  std::vector<std::string> log_json_lines;  // one JSON object per routine
  uint64_t clusters = 0;
  double seconds = 0;
};

/// Runs the whole pipeline on `input`. Throws InputError / PlyError / IoError for bad input (no
/// output is left behind: every file is written to a temporary name and renamed when complete).
RunResult run_pipeline(const std::string& input, const RunOptions& options);

/// The least --memory-budget a run of a scan of `vertices` vertices and `faces` faces stays within,
/// from the figures the run sizes its clusters with: what it holds per input vertex (measured at
/// the floor), one cluster of the smallest size the run makes (100,000 faces, or the whole scan)
/// in flight, the partition's smallest buffer and the process itself. Below it the run still
/// works but goes over its budget.
uint64_t run_memory_floor(uint64_t vertices, uint64_t faces);


}  // namespace gravifix
