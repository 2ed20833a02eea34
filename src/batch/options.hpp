#pragma once
// The options of `gravifix batch` (cli/batch_command.cpp parses them), the options text that a model's record is made for, and the
// children's command lines with the memory each may use.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "batch/row.hpp"

namespace gravifix::batch {

struct BatchOptions {
  std::string in_dir, out_dir;
  unsigned jobs = 0;                         // 0: one per core
  bool jobs_given = false;                   // --jobs on the command line
  uint64_t memory_budget = uint64_t(4) << 30;
  bool budget_given = false;                 // --memory-budget on the command line
  uint64_t max_memory = 0;                   // the allocation (--max-memory); 0: none given
  double time_limit_seconds = 0;             // per child; 0: none
  uint64_t max_shells = 10;                  // more: skipped as unmerged scans
  bool require_colour = false;
  unsigned shard_index = 0, shard_count = 1;
  // Passed to every `gravifix run`.
  std::vector<uint64_t> targets = {1000000, 100000, 50000};
  uint64_t min_vertices = 50000;
  uint32_t max_iterations = 10;
  bool measure_error = true;
  uint64_t cluster_faces = 0;
  unsigned threads = 0;                      // per child; 0: chosen from the jobs in flight
  // The batch itself.
  bool timings = true, quiet = false, rehash = false, redo = false;
  bool plan = false;                         // --plan: print what each model needs, do nothing
  bool report = false;                       // every run writes its report; the batch writes OUT_DIR/report.html
  std::string gravifix;                      // the binary the children run; empty: this one
};

/// Checks the options as parsed and fills in what was left to the batch: with --max-memory M and no
/// --memory-budget, the budget is M less kBatchProcessBytes; no --jobs, one per core; no
/// --gravifix, this binary. Throws std::invalid_argument (a bad command line) for a missing input
/// or output folder, a budget the allocation cannot hold, or a --gravifix that is not executable.
void complete_options(BatchOptions& options);

/// What decides a model's outputs and its outcome, the `options` column: the run options
/// ("targets=...;min_vertices=...;...;cluster_faces=N"), then ";", then the skip rules
/// ("max_shells=N;require_colour=yes|no"). A record made under other run options is not reused; a
/// record made under other skip rules is decided again from its diagnosis. Resources (jobs,
/// threads, time limit) are in neither: they change how fast, not what; for the budget see
/// run_memory.
std::string run_options_text(const BatchOptions& options);
std::string options_text(const BatchOptions& options);

/// Why the skip rules skip a diagnosed model (point cloud, too many shells, no colour when
/// required), or nullopt when it is to be run.
struct SkipDecision {
  std::string cause, reason;
};
std::optional<SkipDecision> skip_rule(const BatchRow& diagnosed, const BatchOptions& options);

/// "summary" or "summary.shard-I-of-N": the base name of the summary files.
std::string summary_base_name(const BatchOptions& options);

/// The bytes reserved for (and given as --memory-budget to) a child: an estimate rounded up and
/// capped at the budget, so a model the budget cannot hold runs alone with all of it. It depends on
/// the model and the budget only, never on what else runs, so outputs do not depend on scheduling.
uint64_t diagnose_memory(uint64_t file_bytes, uint64_t budget);
uint64_t run_memory(uint64_t faces, uint64_t budget);

/// What the batch process itself may use beside its children's budget (its tables, the captured
/// output of the children): an allocation must hold the budget plus this.
inline constexpr uint64_t kBatchProcessBytes = uint64_t(64) << 20;

/// The most a model needs at once when the budget is `budget`: its diagnosis (the estimate
/// diagnose_memory caps) or its run (the reservation run_memory gives it, and never less than the
/// run's own floor, run_memory_floor), whichever is more; the diagnosis alone when the header
/// declares no faces (nothing to run). Above the budget, the model cannot run within it.
uint64_t planned_peak(uint64_t file_bytes, uint64_t vertices, uint64_t faces, uint64_t budget);

/// The face count a row's diagnosis read from the header (0 when there is none): what run_memory
/// is computed from, at the first run and when a rerun checks a record.
uint64_t header_faces(const BatchRow& row);

/// `gravifix diagnose --csv REL` and `gravifix run REL --out STAGING ...`, run in IN_DIR so that
/// messages name the model by its relative path.
/// `converted`: for an STL or OBJ model, where its diagnose child leaves the converted PLY for its
/// run child (`diagnose --keep-converted`, `run --converted`); empty for a PLY, or a run that
/// converts for itself (no diagnosis this batch).
std::vector<std::string> diagnose_argv(const BatchOptions& options, const std::string& rel,
                                       const std::string& converted = {});
std::vector<std::string> run_argv(const BatchOptions& options, const std::string& rel, const std::string& staging,
                                  const std::string& converted,
                                  uint64_t memory, unsigned threads);

}  // namespace gravifix::batch
