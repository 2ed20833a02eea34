#include "batch/runner.hpp"

#include <poll.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace gravifix::batch {

namespace {

struct Running {
  BatchTask task;
  std::unique_ptr<Child> child;
};

// The first queued task that fits in what the running ones leave free; the biggest when none runs
// (a task never reserves more than the budget, so it fits an idle budget).
std::size_t next_fitting(const std::vector<BatchTask>& queue, uint64_t free_memory, bool idle) {
  for (std::size_t i = 0; i < queue.size(); ++i)
    if (queue[i].memory <= free_memory) return i;
  return idle ? 0 : queue.size();
}

}  // namespace

bool run_tasks(std::vector<BatchTask> tasks, const RunnerLimits& limits, const TaskEvents& events) {
  std::stable_sort(tasks.begin(), tasks.end(),
                   [](const BatchTask& a, const BatchTask& b) { return a.memory > b.memory; });
  std::vector<BatchTask> queue = std::move(tasks);
  std::vector<Running> running;
  uint64_t reserved = 0;
  const unsigned jobs = std::max(1u, limits.jobs);
  while (!queue.empty() || !running.empty()) {
    if (InterruptGuard::signal_received()) {
      for (auto& r : running) r.child->kill_now();
      running.clear();  // ~Child reaps
      return false;
    }
    while (!queue.empty() && running.size() < jobs) {
      const uint64_t free_memory = limits.memory_budget > reserved ? limits.memory_budget - reserved : 0;
      const std::size_t i = next_fitting(queue, free_memory, running.empty());
      if (i == queue.size()) break;
      Running r{std::move(queue[i]), nullptr};
      queue.erase(queue.begin() + std::ptrdiff_t(i));
      r.child = std::make_unique<Child>(r.task.spec);
      reserved += r.task.memory;
      if (events.started) events.started(r.task);
      running.push_back(std::move(r));
    }

    std::vector<pollfd> fds{{InterruptGuard::wake_fd(), POLLIN, 0}};
    int wait_ms = 1000;
    for (const auto& r : running) {
      bool open = false;
      for (int fd : {r.child->stdout_fd(), r.child->stderr_fd()})
        if (fd >= 0) {
          fds.push_back({fd, POLLIN, 0});
          open = true;
        }
      if (!open) wait_ms = std::min(wait_ms, 10);  // pipes closed: the child is exiting
      if (limits.time_limit_seconds > 0) {
        const double left = limits.time_limit_seconds - r.child->seconds();
        wait_ms = std::min(wait_ms, std::max(0, int(std::ceil(left * 1000))));
      }
    }
    ::poll(fds.data(), fds.size(), wait_ms);
    if (events.tick) events.tick();

    for (std::size_t k = 0; k < running.size();) {
      Running& r = running[k];
      const auto drain = [&] {
        r.child->drain([&](const std::string& line) {
          if (events.stderr_line) events.stderr_line(r.task, line);
        });
      };
      drain();
      if (limits.time_limit_seconds > 0 && !r.child->timed_out && r.child->seconds() >= limits.time_limit_seconds) {
        r.child->timed_out = true;
        r.child->kill_now();
      }
      ChildEnd end;
      if (!r.child->reap(end, false)) {
        ++k;
        continue;
      }
      drain();  // what it wrote just before it ended
      reserved -= r.task.memory;
      if (events.finished) events.finished(r.task, *r.child, end);
      running.erase(running.begin() + std::ptrdiff_t(k));
    }
  }
  return true;
}

}  // namespace gravifix::batch
