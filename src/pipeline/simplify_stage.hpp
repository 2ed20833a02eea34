#pragma once
// Stage 7 of `run` (docs/run.md): simplify the stitched mesh. When it holds more than 1.2x the
// vertices the global pass was planned for (the band enters it at full resolution and grows with
// the cluster count), it is first reduced piece by piece (piecewise_simplify.hpp); then the one
// global QEM pass, guarded against crossings (simplify_guarded), makes every level's snapshot.
#include "kd_cells.hpp"
#include "simplify/qem_simplify.hpp"
#include "stitch_stage.hpp"

namespace gravifix {

class RunReporter;
struct RunInput;

/// Leaves `stitch.stitched` empty (the levels hold what is needed of it) and maps
/// `stitch.stitched_clean_index` to the vertices of the mesh the global pass started from.
SimplifyResult simplify_stitched(const RunInput& run, const KdCells& cells, StitchResult& stitch, RunReporter& report);

}  // namespace gravifix
