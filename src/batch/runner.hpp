#pragma once
// Runs the batch's child processes: at most `jobs` at a time, and only as many as fit the memory
// budget together (each task reserves its estimated need, never more than the whole budget, so a big
// model runs alone and small ones run side by side). Tasks are started biggest first, and a smaller
// one is started in a gap a bigger one does not fit. A child over the time limit is killed.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "batch/child.hpp"

namespace gravifix::batch {

struct BatchTask {
  std::size_t model = 0;  // index into the batch's list of models
  uint64_t memory = 0;    // bytes reserved while it runs (at most the budget)
  ChildSpec spec;
};

struct RunnerLimits {
  unsigned jobs = 1;
  uint64_t memory_budget = 0;
  double time_limit_seconds = 0;  // 0: none
};

struct TaskEvents {
  std::function<void(const BatchTask&)> started;
  std::function<void(const BatchTask&, const std::string& line)> stderr_line;
  std::function<void(const BatchTask&, const Child&, const ChildEnd&)> finished;
  std::function<void()> tick;  // about once a second, for the progress display
};

/// Runs every task to its end. Returns false when a signal arrived (InterruptGuard): the children
/// still running were killed and reaped, and their `finished` was not called.
bool run_tasks(std::vector<BatchTask> tasks, const RunnerLimits& limits, const TaskEvents& events);

}  // namespace gravifix::batch
