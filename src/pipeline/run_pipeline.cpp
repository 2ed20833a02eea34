#include "run_pipeline.hpp"

#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "band_stage.hpp"
#include "cluster_stage.hpp"
#include "levels_stage.hpp"
#include "partition_stage.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "simplify_stage.hpp"
#include "core/memory.hpp"
#include "stitch_stage.hpp"
#include "stream/atomic_write.hpp"
#include "core/errors.hpp"
#include "stream/mapped_file.hpp"
#include "verify_stage.hpp"

namespace gravifix {

namespace {

// What a stage's results leave to free runs between the stages' lines: timed as its own line.
template <class Fn>
void between(RunReporter& report, const char* after, Fn&& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  fn();
  report.between(after, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

// The stages of docs/run.md, in order; run_pipeline below reports a change of the input as what
// went wrong.
RunResult run_stages(const std::string& input, const RunOptions& opt) {
  RunReporter report(opt);
  RunResult r;
  // The output folder is made when missing, as `batch` does (not for an input that is not there:
  // its error comes when it is opened).
  if (std::filesystem::is_regular_file(input)) make_output_folder(opt.out_dir);
  const RunInput run = map_and_plan(run_files(input, opt), opt, report);  // 1. map and plan
  Partition part = partition_input(run, report);                           // 2. partition
  r.clusters = part.cells->cell_count();
  ClusterOutputs clusters = clean_clusters(run, part, report);             // 3. clean clusters
  CleanLog& clean = clusters.log;
  std::unique_ptr<KdCells> cells;
  between(report, "clusters", [&] {
    cells = std::move(part.cells);
    part = Partition();
    trim_heap();
  });
  StitchResult st;
  double band_seconds = 0;
  {  // the band's faces and the created vertices go once the clean mesh is written
    BandResult band = clean_band(run, *cells, clusters, clean, report);  // 4. clean band
    band_seconds = band.seconds;
    st = stitch_and_write(run, clusters, band, clean, report);           // 5. stitch and write
    between(report, "stitch and write clean", [&] {  // and the clusters' chunk files
      band = BandResult();
      for (auto* store : {&clusters.full, &clusters.pre, &clusters.band, &clusters.rim, &clusters.created,
                          &clusters.native, &clusters.created_attributes})
        store->reset();
      trim_heap();
    });
  }
  verify_written(run, r.clusters, st, clean, report);                          // 6. verify written
  StatusString status;
  between(report, "verify", [&] {
    report_clean_log(report, input, clean, clusters.seconds + band_seconds);
    r.clean_ok = clean.success;
    r.clean_path = run.files.clean_path;
    status = clean_status(clean);
  });
  if (st.clean_vertices < run.plan.min_vertices) {
    report.log() << "clean mesh has " << st.clean_vertices << " vertices, under " << run.plan.min_vertices
                 << ": no levels made\n";
  } else {
    SimplifyResult levels = simplify_stitched(run, *cells, st, report);       // 7. simplify
    make_run_levels(run, levels, st, status, r, report);                       // 8. make levels
    between(report, "make levels", [&] {
      levels = SimplifyResult();
      st = StitchResult();
      trim_heap();
    });
  }
  run.in().check_unchanged();
  write_run_logs(report, run.files.out_dir, run.files.stem, status.str(), r);  // 9. report
  report.progress("done", 1, 1);
  return r;
}

}  // namespace

RunResult run_pipeline(const std::string& input, const RunOptions& opt) {
  // Each stage that read the input checks it (in.check_unchanged) before its results are used or
  // written. But the zero pages a truncation leaves (stream/input_watch.hpp) read as garbage that
  // other checks may trip over first: whatever a stage threw, a change of the input is the error.
  const std::string before = file_identity(input);
  try {
    return run_stages(input, opt);
  } catch (const InputChangedError&) {
    throw;
  } catch (const FaceSoupError& e) {
    throw InputError(input + ": " + e.what());
  } catch (...) {
    if (take_read_fault(input))
      throw InputChangedError(input, "a read of it failed: it was truncated or the disk returned a read error");
    if (!before.empty() && file_identity(input) != before) throw InputChangedError(input, "it was modified or replaced");
    throw;
  }
}

}  // namespace gravifix
