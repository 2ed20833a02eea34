#include <tbb/global_control.h>

#include <memory>
#include <stdexcept>

#include "convert.hpp"
#include "gravifix/run.hpp"
#include "pipeline/run_pipeline.hpp"

namespace gravifix::api {

RunResult run(const std::string& input, const std::string& out_dir, const RunOptions& options,
              const ProgressCallback& progress) {
  if (options.memory_budget == 0) throw std::invalid_argument("run: memory_budget is 0 bytes");
  for (uint64_t t : options.targets)
    if (t == 0) throw std::invalid_argument("run: a target of 0 vertices");
  gravifix::RunOptions o;
  o.out_dir = out_dir;
  o.memory_budget = options.memory_budget;
  o.threads = options.threads;
  o.targets = options.targets;
  o.min_vertices = options.min_vertices;
  o.max_iterations = options.max_iterations;
  o.measure_error = options.measure_error;
  o.temp_dir = options.temp_dir;
  if (progress)
    o.progress = [&](const RunProgress& p) {
      Progress q;
      q.stage = p.stage;
      q.done = p.done;
      q.total = p.total;
      q.elapsed_seconds = p.elapsed_seconds;
      q.eta_seconds = p.eta_seconds;
      // Thrown from inside the pipeline (maybe from a worker thread, which TBB carries to this
      // one): the pipeline's temporary folder and unfinished outputs are removed on the way out.
      // At "done" every file is written: nothing is left to cancel.
      if (!progress(q) && p.stage != "done") throw Cancelled();
    };
  // TBB's limit is process-wide; it holds while this call runs.
  std::unique_ptr<tbb::global_control> limit;
  if (options.threads)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, options.threads);
  return detail::translate_errors([&] {
    gravifix::RunResult r = run_pipeline(input, o);
    RunResult out;
    out.status = r.status;
    out.clean_ok = r.clean_ok;
    out.levels_ok = r.levels_ok;
    out.clean_path = r.clean_path;
    out.level_paths = r.level_paths;
    out.log = r.log_text;
    out.log_json_lines = r.log_json_lines;
    out.clusters = r.clusters;
    out.seconds = r.seconds;
    if (progress) {
      Progress q;
      q.stage = "log";
      q.done = q.total = 1;
      q.elapsed_seconds = r.seconds;
      q.message = r.log_text;
      progress(q);  // the run is complete: false cancels nothing
    }
    return out;
  });
}

}  // namespace gravifix::api
