#pragma once
// The visual report of one run: DIR/SCAN_report.html and its pictures in DIR/report/, made from
// the files `gravifix run` wrote (SCAN.log.jsonl, SCAN_clean.ply, the levels) and the input when
// it is still there. Self-contained: no network, no script from outside.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gravifix::report {

struct RunReportOptions {
  int width = 1024, height = 768;  // pixels of every picture (thumbnails are 256 wide)
  /// The input scan; empty: the path the log names (relative to the current folder or to the log's).
  std::string input;
  /// Meshes with more faces are not loaded whole: the input is then not drawn, and the clean mesh
  /// (its picture and the heat maps' reference) is replaced by the finest level; the page says so.
  /// 12M faces hold about 1.3 GB while drawn.
  uint64_t max_faces_in_core = 12000000;
};

struct RunReport {
  std::string html_path;
  std::vector<std::string> pictures;  // every PNG written
  std::vector<std::string> notes;     // what could not be drawn and why (also on the page)
  struct Step {
    std::string name;  // load clean, input, clean, levels, page
    double seconds = 0;
    uint64_t peak_rss_bytes = 0;  // the process's peak at the step's end (getrusage)
  };
  std::vector<Step> timings;
  double seconds = 0;
};

/// Writes the report of the run logged in `log_path` (DIR/SCAN.log.jsonl). Every file is written
/// under a temporary name and renamed when complete. Throws InputError naming the file that is
/// missing or unreadable (the log, the clean mesh, a level), IoError when an output cannot be written.
RunReport write_run_report(const std::string& log_path, const RunReportOptions& options = {});

}  // namespace gravifix::report
