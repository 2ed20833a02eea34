// `gravifix batch IN_DIR --out OUT_DIR` and `gravifix batch --plan IN_DIR`: the command line, then
// the batch (batch/batch.hpp) or its plan (batch/plan.hpp).
#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "batch/batch.hpp"
#include "batch/plan.hpp"
#include "commands.hpp"

namespace gravifix::cli {

namespace {

batch::BatchOptions parse_batch_options(const std::vector<std::string>& args) {
  batch::BatchOptions o;
  const std::vector<std::string> dirs =
      Args("batch")
          .text({"--out", "-o"}, o.out_dir)
          .value({"--jobs", "-j"},
                 [&](const std::string& t, const std::string& opt) {
                   o.jobs = unsigned(std::max<uint64_t>(1, parse_count(t, opt, 0, UINT32_MAX)));
                   o.jobs_given = true;
                 })
          .value("--memory-budget",
                 [&](const std::string& t, const std::string& opt) {
                   o.memory_budget = parse_byte_size(t, opt);
                   o.budget_given = true;
                 })
          .size("--max-memory", o.max_memory)
          .flag("--plan", o.plan)
          .value("--time-limit",
                 [&](const std::string& t, const std::string& opt) {
                   o.time_limit_seconds = parse_seconds(t, opt);
                 })
          .count("--max-shells", o.max_shells)
          .flag({"--require-colour", "--require-color"}, o.require_colour)
          .value("--shard",
                 [&](const std::string& t, const std::string& opt) {
                   std::tie(o.shard_index, o.shard_count) = parse_shard(t, opt);
                 })
          .targets("--targets", o.targets)
          .count("--min-vertices", o.min_vertices)
          .count("--max-iterations", o.max_iterations)
          .flag("--no-error", o.measure_error, false)
          .count("--cluster-faces", o.cluster_faces)
          .count("--threads", o.threads)
          .flag("--no-timings", o.timings, false)
          .flag("--quiet", o.quiet)
          .flag("--rehash", o.rehash)
          .flag("--redo", o.redo)
          .flag("--report", o.report)
          .text("--gravifix", o.gravifix)
          .parse(args);
  if (dirs.size() > 1)
    throw std::invalid_argument("batch: one input folder at a time (got \"" + dirs[0] + "\" and \"" +
                                dirs[1] + "\")");
  if (!dirs.empty()) o.in_dir = dirs[0];
  batch::complete_options(o);
  return o;
}

}  // namespace

int batch_command(const std::vector<std::string>& args) {
  batch::BatchOptions options = parse_batch_options(args);
  if (options.plan) return batch::print_batch_plan(options, std::cout);
  return batch::run_batch(std::move(options), std::cout, std::cerr);
}

}  // namespace gravifix::cli
