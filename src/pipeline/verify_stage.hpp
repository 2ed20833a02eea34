#pragma once
// Stage 6 of `run` (docs/run.md): verify the clean mesh as written. The file is partitioned and
// counted again (verify_output.hpp) while the stitched mesh waits on disk (parked_mesh.hpp); the
// result completes the scan's clean log (its output diagnosis, what remains, success).
#include <cstdint>

#include "mesh/clean.hpp"
#include "stitch_stage.hpp"

namespace gravifix {

class RunReporter;
struct RunInput;

void verify_written(const RunInput& run, uint32_t clusters, StitchResult& stitch, CleanLog& clean, RunReporter& report);

}  // namespace gravifix
