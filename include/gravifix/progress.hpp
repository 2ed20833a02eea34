#pragma once
/// \file gravifix/progress.hpp
/// Progress and log lines reach the caller through one callback; gravifix itself never prints
/// and never exits.
#include <cstdint>
#include <functional>
#include <string>

namespace gravifix::api {

struct Progress {
  /// The step: "read", "diagnose", "clean", "simplify", "level", "compare", "write", or a stage of
  /// run ("map", "partition", "clusters", "band and stitch", "verify", "simplify", "level 100K",
  /// "done", and last "log").
  std::string stage;
  uint64_t done = 0, total = 0;  // units of the stage (clusters, levels); total 0: unknown
  double elapsed_seconds = 0;    // since the call started
  double eta_seconds = -1;       // run only: estimated time left, -1 when unknown
  /// A log line for people when the step produced one (what the CLI prints), else empty.
  std::string message;
};

/// Called from the calling thread or, during run's clusters, from a worker thread (one call at a
/// time). Return true to go on, false to cancel: the call then throws gravifix::api::Cancelled at
/// its next progress point (between steps; a single step such as clean's repair loop runs to its
/// end first).
using ProgressCallback = std::function<bool(const Progress&)>;

}  // namespace gravifix::api
