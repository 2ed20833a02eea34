#pragma once
// The parts of a run's SCAN.log.jsonl (docs/run.md, *Report*) that its report shows.
#include <cstdint>
#include <string>
#include <vector>

namespace gravifix::report {

struct LogStage {
  std::string routine;
  double seconds = 0;
  uint64_t peak_rss_bytes = 0;        // the process's peak so far
  uint64_t stage_peak_rss_bytes = 0;  // the stage's own peak (GRAVIFIX_STAGE_PEAKS=1), 0 when absent
};

struct LogLevel {
  std::string name;  // "1M", "100K", ...
  uint64_t vertices = 0, faces = 0;
  double max_error_percent = -1, mean_error_percent = -1;  // -1: not measured
  bool repaired = false, clean = false;
  std::string file;  // the level's file name (in the log's folder)
};

struct RunLog {
  std::string path;     // the log file
  std::string stem;     // SCAN
  std::string input;    // the input as the run named it (may be relative to where it ran)
  std::string status;   // the status string
  double seconds = 0;   // the whole run
  uint64_t peak_rss_bytes = 0;
  uint64_t clean_faces = 0, clean_vertices = 0;
  std::vector<LogStage> stages;  // every line, in order
  std::vector<LogLevel> levels;
};

/// Reads DIR/SCAN.log.jsonl. Throws InputError naming the file (and the line) when it cannot be
/// read, a line is not JSON, or the run's final line (with its status) is missing.
RunLog read_run_log(const std::string& path);

}  // namespace gravifix::report
