#pragma once
/// \file gravifix/run.hpp
/// The whole pipeline on a file (`gravifix run`, docs/run.md): diagnose, clean, levels, log and
/// status, for a scan of any size in memory bounded by a budget.
#include <cstdint>
#include <string>
#include <vector>

#include "progress.hpp"

namespace gravifix::api {

struct RunOptions {
  uint64_t memory_budget = uint64_t(768) << 20;  // bytes the run plans for
  unsigned threads = 0;                          // 0: every core
  std::vector<uint64_t> targets = {1000000, 100000, 50000};
  uint64_t min_vertices = 50000;                 // no levels for a clean mesh under this many vertices
  uint32_t max_iterations = 10;                  // of the clean loop
  bool measure_error = true;                     // each level's distance to the clean mesh
  std::string temp_dir;                          // for chunk files; empty: the output folder
};

struct RunResult {
  std::string status;                 // the status string (docs/status-string.md)
  bool clean_ok = false;              // the clean mesh passed every check
  bool levels_ok = true;              // every level passed its checks
  std::string clean_path;             // OUT_DIR/SCAN_clean.ply
  std::vector<std::string> level_paths;
  std::string log;                    // SCAN.log's text
  std::vector<std::string> log_json_lines;  // SCAN.log.jsonl, one JSON object per line
  uint64_t clusters = 0;
  double seconds = 0;
};

/// Runs the pipeline on `input`, writing into `out_dir` (made when missing; empty: beside the
/// input) the files `gravifix run` writes. Every file is written under a temporary name and
/// renamed when complete: after an error or a cancel no temporary file or chunk folder is left,
/// and no output after an error in reading the input; a cancel keeps the outputs finished before
/// it (complete files: SCAN_clean.ply once the stage "simplify" has begun). The last progress
/// call, stage "log", carries the run's log text as its message.
/// `threads` limits TBB's threads process-wide while the call runs.
/// \throw PlyError, IoError, InputError (a point cloud, no usable triangle), std::invalid_argument
///        (a zero budget or target), Cancelled.
RunResult run(const std::string& input, const std::string& out_dir, const RunOptions& options = {},
              const ProgressCallback& progress = {});

}  // namespace gravifix::api
