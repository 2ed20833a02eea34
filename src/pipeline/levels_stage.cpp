#include "levels_stage.hpp"

#include <chrono>

#include "level_error.hpp"
#include "levels.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"

namespace gravifix {

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Each level's error against the clean mesh as written, streamed from the file.
void measure_errors(const RunInput& run, const SimplifyResult& sr, const StitchResult& st,
                    std::vector<LevelOutcome>& outcomes, RunReporter& report) {
  report.progress("measure error", 0, 1);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<const IndexedMesh*> meshes;
  for (const SimplifyLevel& l : sr.levels) meshes.push_back(&l.mesh);
  // Each level vertex's clean id, as its file's orig_index: the clean vertices a level keeps are
  // at distance 0 from it and not searched.
  std::vector<std::vector<uint32_t>> clean_ids(sr.levels.size());
  for (std::size_t i = 0; i < sr.levels.size(); ++i)
    for (const uint32_t v : sr.levels[i].original_index) clean_ids[i].push_back(st.stitched_clean_index[v]);
  const std::vector<LevelError> errs =
      measure_level_errors(run.files.clean_path, meshes, run.temp_path(), 500000, 1000000, &clean_ids);
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    outcomes[i].set_error(errs[i].max_percent(), errs[i].mean_percent());
    outcomes[i].compare_seconds = errs[i].seconds;
  }
  report.step("measure error", since(t0), JsonFields().add("levels", errs.size()), take_stage_peak());
  if (!errs.empty()) {
    double own = 0;
    for (const LevelError& e : errs) own += e.seconds;
    report.log() << "level errors against the clean mesh as written: " << errs[0].clean_samples << " clean samples ("
                 << (errs[0].centroids_sampled ? "vertices and face centroids" : "vertices") << "), in " << since(t0)
                 << " s (each level's own searches in its line, " << own << " s together; the rest reads the clean "
                 << "file in blocks and indexes them)\n";
  }
}

}  // namespace

void make_run_levels(const RunInput& run, SimplifyResult& sr, const StitchResult& st, StatusString& status,
                     RunResult& r, RunReporter& report) {
  SimplifyOptions so;
  so.targets = run.plan.targets;
  so.recompute_normals = run.plan.recompute_normals;
  LevelOutput out;
  out.folder = run.files.out_dir.string();
  out.stem = run.files.stem;
  out.source_name = run.files.name;
  out.index_map = &st.stitched_clean_index;
  std::vector<uint64_t> level_peaks;
  LevelHooks hooks;
  hooks.before = [&](std::size_t i) {
    report.progress("level " + level_name(sr.levels[i].target), i, sr.levels.size());
    run.in().check_unchanged();
  };
  hooks.after = [&](std::size_t, const LevelOutcome& o) {
    trim_heap();
    level_peaks.push_back(take_stage_peak());
    r.level_paths.push_back(o.path);
  };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<LevelOutcome> outcomes = make_levels(sr, so, out, nullptr, hooks);
  report.routine("check and write levels", since(t0), JsonFields().add("levels", outcomes.size()));
  if (!sr.levels.empty() && run.plan.measure_error) {
    measure_errors(run, sr, st, outcomes, report);
  } else {
    for (LevelOutcome& o : outcomes) o.set_error(-1, -1);
  }
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    const LevelOutcome& o = outcomes[i];
    report.routine("level " + o.name, o.check_seconds + o.write_seconds + o.compare_seconds, to_json(o), level_peaks[i]);
    report.log() << o.log_line() << "\n";
    if (!o.clean) r.levels_ok = false;
    status.fields.push_back(o.status);
  }
}

}  // namespace gravifix
