#include "batch/options.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "pipeline/run_pipeline.hpp"

namespace gravifix::batch {

namespace {

// A path that a child's option parser cannot take for an option.
std::string as_operand(const std::string& rel) { return rel.starts_with("-") ? "./" + rel : rel; }

constexpr uint64_t kMiB = uint64_t(1) << 20;

// "1000000,100000,50000", as --targets takes it.
std::string targets_text(const std::vector<uint64_t>& targets) {
  std::string text;
  for (uint64_t t : targets) text += (text.empty() ? "" : ",") + std::to_string(t);
  return text;
}

}  // namespace

void complete_options(BatchOptions& o) {
  if (o.in_dir.empty()) throw std::invalid_argument("batch: give the folder of PLY scans");
  if (o.out_dir.empty() && !o.plan) throw std::invalid_argument("batch: give the output folder with --out DIR");
  if (o.max_memory && !o.budget_given) {
    if (o.max_memory <= kBatchProcessBytes + 16 * kMiB)
      throw std::invalid_argument("batch: --max-memory " + std::to_string(o.max_memory >> 20) +
                                  " MiB leaves no memory for the models (the batch process keeps 64 MiB)");
    o.memory_budget = o.max_memory - kBatchProcessBytes;
  }
  if (o.max_memory && o.memory_budget + kBatchProcessBytes > o.max_memory)
    throw std::invalid_argument("batch: --memory-budget " + std::to_string(o.memory_budget >> 20) +
                                " MiB and the batch process's 64 MiB are more than --max-memory " +
                                std::to_string(o.max_memory >> 20) +
                                " MiB (the allocation): ask for more memory or give a smaller budget; nothing was done");
  if (o.jobs == 0) o.jobs = std::max(1u, std::thread::hardware_concurrency());
  if (o.gravifix.empty()) o.gravifix = std::filesystem::read_symlink("/proc/self/exe").string();
  else o.gravifix = std::filesystem::absolute(o.gravifix).string();  // children run in IN_DIR
  if (::access(o.gravifix.c_str(), X_OK) != 0)  // else every model would fail the same way
    throw std::invalid_argument("batch: --gravifix " + o.gravifix + " is not an executable file");
}

std::string run_options_text(const BatchOptions& o) {
  return "targets=" + targets_text(o.targets) + ";min_vertices=" + std::to_string(o.min_vertices) +
         ";max_iterations=" + std::to_string(o.max_iterations) + ";error=" + (o.measure_error ? "yes" : "no") +
         ";cluster_faces=" + std::to_string(o.cluster_faces);
}

std::string options_text(const BatchOptions& o) {
  return run_options_text(o) + ";max_shells=" + std::to_string(o.max_shells) +
         ";require_colour=" + (o.require_colour ? "yes" : "no");
}

std::optional<SkipDecision> skip_rule(const BatchRow& r, const BatchOptions& o) {
  if (r.point_cloud == "yes") return SkipDecision{"point_cloud", "point cloud (no faces): no surface to clean"};
  // Shells as clean sees them, after identical coordinates are welded: a triangle soup (an STL
  // converted to PLY, every face with its own corners) is one surface, not a face per shell. A
  // record written before records kept the welded count has none: the rule is not applied to it
  // (its raw count made a rerun skip a soup the first batch had done, and remove its outputs).
  const std::string& counted = r.welded_shells;
  const uint64_t shells = counted.empty() ? 0 : std::stoull(counted);
  if (shells > o.max_shells)
    return SkipDecision{"too_many_shells", counted + " shells (identical coordinates welded), more than " +
                                               std::to_string(o.max_shells) + " (unmerged scans?)"};
  if (o.require_colour && r.colour != "yes") return SkipDecision{"no_colour", "no vertex colour (--require-colour)"};
  return std::nullopt;
}

std::string summary_base_name(const BatchOptions& o) {
  if (o.shard_count <= 1) return "summary";
  return "summary.shard-" + std::to_string(o.shard_index) + "-of-" + std::to_string(o.shard_count);
}

// Measured on this project's scans (docs/scale-out.md): `diagnose` peaks near 3x the size of a
// binary file (2.0 GiB at 27M faces), the in-core `run` near 250 bytes a face (51 MB at 200K
// faces). The estimates round both up: too high only costs parallelism, too low risks the machine.
namespace {
uint64_t diagnose_estimate(uint64_t file_bytes) { return 32 * kMiB + 4 * file_bytes; }
}  // namespace

uint64_t diagnose_memory(uint64_t file_bytes, uint64_t budget) {
  return std::min(budget, diagnose_estimate(file_bytes));
}

uint64_t run_memory(uint64_t faces, uint64_t budget) {
  return std::min(budget, std::max(256 * kMiB, 64 * kMiB + 400 * faces));
}

uint64_t planned_peak(uint64_t file_bytes, uint64_t vertices, uint64_t faces, uint64_t budget) {
  if (faces == 0) return diagnose_estimate(file_bytes);  // no run: a point cloud, or no header to read
  return std::max(diagnose_estimate(file_bytes), std::max(run_memory(faces, budget), run_memory_floor(vertices, faces)));
}

uint64_t header_faces(const BatchRow& row) {
  return row.faces.empty() ? 0 : std::stoull(row.faces);
}

std::vector<std::string> diagnose_argv(const BatchOptions& o, const std::string& rel, const std::string& converted) {
  if (converted.empty()) return {o.gravifix, "diagnose", "--csv", as_operand(rel)};
  return {o.gravifix, "diagnose", "--csv", "--keep-converted", converted, as_operand(rel)};
}

std::vector<std::string> run_argv(const BatchOptions& o, const std::string& rel, const std::string& staging,
                                  const std::string& converted, uint64_t memory, unsigned threads) {
  std::vector<std::string> argv = {o.gravifix, "run", as_operand(rel), "--out", staging,
                                   "--memory-budget", std::to_string(memory), "--threads", std::to_string(threads),
                                   "--targets", targets_text(o.targets), "--min-vertices", std::to_string(o.min_vertices),
                                   "--max-iterations", std::to_string(o.max_iterations)};
  if (!o.measure_error) argv.push_back("--no-error");
  if (o.cluster_faces) argv.insert(argv.end(), {"--cluster-faces", std::to_string(o.cluster_faces)});
  if (o.report) argv.push_back("--report");
  if (!converted.empty()) argv.insert(argv.end(), {"--converted", converted});
  return argv;
}

}  // namespace gravifix::batch
