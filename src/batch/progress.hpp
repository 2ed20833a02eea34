#pragma once
// The batch's progress on stderr: on a terminal one line rewritten in place (models settled / total,
// elapsed, estimated time left, the models running and their stage); otherwise a plain line per
// model as it is settled, so a log file or a Slurm output file reads top to bottom.
#include <chrono>
#include <cstdint>
#include <map>
#include <string>

#include "batch/row.hpp"

namespace gravifix::batch {

class BatchProgress {
 public:
  /// `total`: models in this batch (or shard); `settled`: of those, already done by an earlier run.
  BatchProgress(bool enabled, std::size_t total, std::size_t settled);
  ~BatchProgress();
  /// A new phase ("diagnose", "run"); `work` is its amount (bytes or faces), for the estimate.
  void phase(const std::string& name, const std::string& line, uint64_t work);
  void started(const std::string& model);
  void stage(const std::string& model, const std::string& stage);
  /// `work`: this model's share of the phase's work. `final_row`: its row is settled.
  void finished(const std::string& model, uint64_t work, const BatchRow* final_row, double seconds);
  void tick();
  /// A line that stays (on a terminal, above the progress line).
  void note(const std::string& line);

 private:
  std::string eta_text() const;
  void redraw();
  void clear_line();
  bool enabled_, tty_;
  std::size_t total_, settled_;
  std::chrono::steady_clock::time_point start_, phase_start_, last_draw_;
  std::string phase_;
  uint64_t phase_work_ = 0, phase_done_ = 0;
  std::map<std::string, std::string> running_;  // model -> stage
  bool line_shown_ = false;
};

/// 75 s -> "1:15", 3725 s -> "1:02:05".
std::string clock_text(double seconds);

}  // namespace gravifix::batch
