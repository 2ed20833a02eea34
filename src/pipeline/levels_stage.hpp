#pragma once
// Stage 8 of `run` (docs/run.md): make the levels. Each level of the global pass is checked,
// repaired when a collapse broke something, and written with `orig_index` = its vertex's index in
// the clean mesh (make_levels, shared with `simplify`); then every level's error is measured
// against the clean mesh as written (level_error.hpp) unless --no-error.
#include <string>
#include <vector>

#include "mesh/status_string.hpp"
#include "run_pipeline.hpp"
#include "simplify/qem_simplify.hpp"
#include "stitch_stage.hpp"

namespace gravifix {

class RunReporter;
struct RunInput;

/// Adds each level's field to `status` and its path to `result.level_paths`; clears
/// `result.levels_ok` when a level is still not clean after its repair.
void make_run_levels(const RunInput& run, SimplifyResult& levels, const StitchResult& stitch, StatusString& status,
                     RunResult& result, RunReporter& report);

}  // namespace gravifix
