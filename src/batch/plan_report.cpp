// What a collection will need (`gravifix batch --plan IN_DIR [--max-memory M] [--memory-budget B]
// [--jobs J] [--shard I/N]`), so a user asks the scheduler for it. See docs/scale-out.md.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "batch/options.hpp"
#include "batch/plan.hpp"
#include "batch/exit_code.hpp"
#include "core/errors.hpp"

namespace gravifix::batch {

namespace fs = std::filesystem;

namespace {

uint64_t mib_up(uint64_t bytes) { return (bytes + (uint64_t(1) << 20) - 1) >> 20; }

std::string seconds_text(double s) {
  std::ostringstream t;
  if (s < 120) t << std::fixed << std::setprecision(0) << s << " s";
  else if (s < 7200) t << std::fixed << std::setprecision(1) << s / 60 << " min";
  else t << std::fixed << std::setprecision(1) << s / 3600 << " h";
  return t.str();
}

}  // namespace

int print_batch_plan(const BatchOptions& opt, std::ostream& out) {
  std::error_code ec;
  if (!fs::is_directory(opt.in_dir, ec)) throw IoError(opt.in_dir + ": not a folder (batch needs a folder of *.ply)");
  const fs::path in_dir = fs::canonical(opt.in_dir);
  const fs::path out_dir = opt.out_dir.empty() ? fs::path() : fs::weakly_canonical(opt.out_dir);
  const std::vector<BatchModel> models = find_models(in_dir, out_dir);
  if (models.empty()) throw IoError(opt.in_dir + ": no *.ply files found");

  // The split is shown for the N asked for (--shard I/N), else for the suggested one.
  std::vector<double> seconds;
  std::vector<uint64_t> peaks;
  const CollectionPlan counted = plan_models(models, 1);
  double total = 0, longest = 0;
  uint64_t faces = 0;
  for (std::size_t m = 0; m < models.size(); ++m) {
    const HeaderCounts& c = counted.counts[m];
    seconds.push_back(estimated_seconds(c.faces));
    peaks.push_back(planned_peak(models[m].bytes, c.vertices, c.faces, opt.memory_budget));
    total += seconds.back();
    longest = std::max(longest, seconds.back());
    faces += c.faces;
  }
  const unsigned shards = opt.shard_count > 1 ? opt.shard_count : suggested_shards(models.size(), total, longest);
  const CollectionPlan plan = plan_models(models, shards);

  std::size_t width = 4;
  for (const auto& m : models) width = std::max(width, m.rel.size());
  out << std::left << std::setw(int(width)) << "path" << std::right << std::setw(12) << "faces" << std::setw(12)
            << "vertices" << std::setw(10) << "peak_MiB" << std::setw(10) << "est_s" << std::setw(7) << "shard" << "\n";
  std::vector<double> load(shards, 0);
  std::size_t too_big = 0;
  for (std::size_t m = 0; m < models.size(); ++m) {
    const HeaderCounts& c = plan.counts[m];
    load[plan.shard[m]] += seconds[m];
    if (peaks[m] > opt.memory_budget) ++too_big;
    out << std::left << std::setw(int(width)) << models[m].rel << std::right << std::setw(12)
              << (c.readable ? std::to_string(c.faces) : "?") << std::setw(12)
              << (c.readable ? std::to_string(c.vertices) : "?") << std::setw(10) << mib_up(peaks[m]) << std::setw(10)
              << std::fixed << std::setprecision(1) << seconds[m] << std::setw(7) << plan.shard[m]
              << (peaks[m] > opt.memory_budget ? "  over the budget" : "") << "\n";
  }
  // Per task: the batch process, and the `jobs` largest peaks at once (one when --jobs is not given).
  const unsigned jobs = std::max(1u, opt.jobs_given ? opt.jobs : 1u);
  std::vector<uint64_t> sorted = peaks;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  uint64_t at_once = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(jobs, sorted.size()); ++i) at_once += sorted[i];
  const uint64_t task_mib = mib_up(at_once + kBatchProcessBytes);

  out << models.size() << " models, " << faces << " faces; estimated " << seconds_text(total)
            << " one model at a time on two cores (" << kSecondsPerFace * 1e6 << " us a face + 1 s a model)\n"
            << "memory budget " << (opt.memory_budget >> 20) << " MiB"
            << (opt.max_memory ? " (--max-memory " + std::to_string(opt.max_memory >> 20) + " MiB less the batch's 64)" : "")
            << "; " << too_big << " models over it\n"
            << "suggested: sbatch --array=0-" << shards - 1 << " (" << shards << (shards == 1 ? " task" : " tasks")
            << ", the longest about " << seconds_text(*std::max_element(load.begin(), load.end()))
            << ") --mem=" << task_mib << "M --cpus-per-task=" << jobs << "\n";
  return too_big ? kNotClean : kOk;
}

}  // namespace gravifix::batch
