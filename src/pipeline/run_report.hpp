#pragma once
// Stage 9 of `run` (docs/run.md), and every text the run reports: SCAN.log for people,
// SCAN.log.jsonl with one JSON object per routine (src/report reads it back), SCAN.status, and the
// progress callback. Each stage hands its summary to `RunReporter`; the JSON fields and the log
// lines of each summary type are written here, by `to_json` and `log_text`, and nowhere else.
#include <chrono>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "mesh/clean.hpp"
#include "run_pipeline.hpp"

namespace gravifix {

struct PartitionStats;
struct ClusterSummary;
struct BandResult;
struct StitchResult;
struct PiecewiseResult;
struct LevelOutcome;
struct OutputCheck;

/// The fields of one JSON object, in the order added: `"key": value` separated by ", ".
class JsonFields {
 public:
  template <std::integral T>
    requires(!std::same_as<T, bool>)
  JsonFields& add(const char* key, T value) {
    return raw(key, std::to_string(value));
  }
  JsonFields& add(const char* key, bool value) { return raw(key, value ? "true" : "false"); }
  JsonFields& add(const char* key, double value);             // json_number
  JsonFields& add(const char* key, const std::string& value);  // json_string
  JsonFields& raw(const char* key, const std::string& json);  // already JSON text
  const std::string& str() const { return text_; }

 private:
  std::string text_;
};

/// Everything `run` reports while it runs: the progress callback, the JSON line of each routine,
/// the text log and the clean log's step timings.
class RunReporter {
 public:
  explicit RunReporter(const RunOptions& options);
  /// Tells the caller's progress callback (a stage starting when `done` is 0: tests may ask for a
  /// pause there, test_pause.hpp).
  void progress(const std::string& stage, uint64_t done, uint64_t total);
  /// The whole run's predicted length, once the clusters' pace gives it: the later stages' ETA.
  void predict_total(double seconds);
  /// One routine's JSON line; `stage_peak` is its own peak resident set (take_stage_peak), 0 to
  /// leave it out.
  void routine(const std::string& name, double seconds, const JsonFields& details, uint64_t stage_peak = 0);
  /// A routine that is also one of the clean log's step timings.
  void step(const std::string& name, double seconds, const JsonFields& details, uint64_t stage_peak = 0) {
    timings_.push_back({name, seconds});
    routine(name, seconds, details, stage_peak);
  }
  /// Time spent between two stages (freeing what one left, destructors), after stage `after`:
  /// summed into the "between stages" line, so the stage lines add up to the run's wall time.
  void between(const std::string& after, double seconds) { between_.push_back({after, seconds}); }
  std::ostringstream& log() { return log_; }
  double elapsed() const;
  const std::vector<StepTiming>& timings() const { return timings_; }
  /// The "between stages" line: each gap reported by between(), and their sum.
  void between_stages_line();
  const std::vector<std::string>& json_lines() const { return json_; }
  std::string text() const { return log_.str(); }

 private:
  const RunOptions& options_;
  std::chrono::steady_clock::time_point start_;
  double predicted_total_ = -1;  // set once clusters finish; later stages count down from it
  double eta_ = -1;
  std::vector<StepTiming> timings_;
  std::vector<StepTiming> between_;
  std::vector<std::string> json_;
  std::ostringstream log_;
};

std::string byte_text(uint64_t bytes);  // "1.5 GiB", "768 MiB"

JsonFields to_json(const PartitionStats& stats, uint32_t clusters);
JsonFields to_json(const ClusterSummary& summary);
JsonFields to_json(const BandResult& band);
JsonFields to_json(const StitchResult& stitch, const std::string& clean_path);
JsonFields to_json(const PiecewiseResult& pieces, uint64_t vertices_in);
JsonFields to_json(const LevelOutcome& level);

std::string log_text(const ClusterSummary& summary);
std::string log_text(const BandResult& band);

/// The scan's clean log (the clusters', the band's, the verification's), as the "clean" routine
/// and in the text log; `seconds`: the clusters' and the band's cleaning.
void report_clean_log(RunReporter& report, const std::string& input, const CleanLog& clean, double seconds);

/// Stage 9: the run's last lines, then SCAN.log, SCAN.log.jsonl and SCAN.status beside the clean
/// mesh (each written whole under a temporary name). Fills `result`'s status, seconds and logs.
void write_run_logs(RunReporter& report, const std::filesystem::path& out_dir, const std::string& stem,
                      const std::string& status, RunResult& result);

}  // namespace gravifix
