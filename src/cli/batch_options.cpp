#include "batch_options.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "commands.hpp"
#include "pipeline/levels.hpp"
#include "pipeline/run_pipeline.hpp"

namespace gravifix::cli {

namespace {

// "3/8" -> {3, 8}, with 0 <= 3 < 8.
std::pair<unsigned, unsigned> parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      const unsigned long i = std::stoul(text.substr(0, slash)), n = std::stoul(text.substr(slash + 1));
      if (n >= 1 && i < n) return {unsigned(i), unsigned(n)};
    }
  } catch (const std::logic_error&) {
  }
  throw std::invalid_argument("batch: --shard \"" + text + "\" must be I/N with 0 <= I < N (e.g. 0/4)");
}

// A path that a child's option parser cannot take for an option.
std::string as_operand(const std::string& rel) { return rel.starts_with("-") ? "./" + rel : rel; }

constexpr uint64_t kMiB = uint64_t(1) << 20;

// "1000000,100000,50000", as --targets takes it.
std::string targets_text(const std::vector<uint64_t>& targets) {
  std::string text;
  for (uint64_t t : targets) text += (text.empty() ? "" : ",") + std::to_string(t);
  return text;
}

double parse_seconds(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double s = -1;
  try {
    s = std::stod(text, &used);
  } catch (const std::logic_error&) {
  }
  if (used != text.size() || !(s > 0)) throw std::invalid_argument("batch: " + option + " \"" + text + "\" is not a number of seconds");
  return s;
}

}  // namespace

BatchOptions parse_batch_options(const std::vector<std::string>& args) {
  BatchOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw std::invalid_argument("batch: " + a + " needs a value");
      return args[++i];
    };
    auto count = [&](const std::string& text) { return parse_count(text, "batch: " + a); };
    if (a == "--out" || a == "-o") o.out_dir = value();
    else if (a == "--jobs" || a == "-j") o.jobs = unsigned(std::max<uint64_t>(1, count(value()))), o.jobs_given = true;
    else if (a == "--memory-budget") o.memory_budget = parse_byte_size(value(), "batch: --memory-budget"), o.budget_given = true;
    else if (a == "--max-memory") o.max_memory = parse_byte_size(value(), "batch: --max-memory");
    else if (a == "--plan") o.plan = true;
    else if (a == "--time-limit") o.time_limit_seconds = parse_seconds(value(), a);
    else if (a == "--max-shells") o.max_shells = count(value());
    else if (a == "--require-colour" || a == "--require-color") o.require_colour = true;
    else if (a == "--shard") std::tie(o.shard_index, o.shard_count) = parse_shard(value());
    else if (a == "--targets") o.targets = parse_level_targets(value(), "batch");
    else if (a == "--min-vertices") o.min_vertices = count(value());
    else if (a == "--max-iterations") o.max_iterations = uint32_t(count(value()));
    else if (a == "--no-error") o.measure_error = false;
    else if (a == "--cluster-faces") o.cluster_faces = count(value());
    else if (a == "--threads") o.threads = unsigned(count(value()));
    else if (a == "--no-timings") o.timings = false;
    else if (a == "--quiet") o.quiet = true;
    else if (a == "--rehash") o.rehash = true;
    else if (a == "--redo") o.redo = true;
    else if (a == "--report") o.report = true;
    else if (a == "--gravifix") o.gravifix = value();
    else if (a.starts_with("-")) throw std::invalid_argument("batch: unknown option " + a);
    else if (o.in_dir.empty()) o.in_dir = a;
    else throw std::invalid_argument("batch: one input folder at a time (got \"" + o.in_dir + "\" and \"" + a + "\")");
  }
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
  return o;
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

std::vector<std::string> diagnose_argv(const BatchOptions& o, const std::string& rel) {
  return {o.gravifix, "diagnose", "--csv", as_operand(rel)};
}

std::vector<std::string> run_argv(const BatchOptions& o, const std::string& rel, const std::string& staging,
                                  uint64_t memory, unsigned threads) {
  std::vector<std::string> argv = {o.gravifix, "run", as_operand(rel), "--out", staging,
                                   "--memory-budget", std::to_string(memory), "--threads", std::to_string(threads),
                                   "--targets", targets_text(o.targets), "--min-vertices", std::to_string(o.min_vertices),
                                   "--max-iterations", std::to_string(o.max_iterations)};
  if (!o.measure_error) argv.push_back("--no-error");
  if (o.cluster_faces) argv.insert(argv.end(), {"--cluster-faces", std::to_string(o.cluster_faces)});
  if (o.report) argv.push_back("--report");
  return argv;
}

}  // namespace gravifix::cli
