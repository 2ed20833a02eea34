#pragma once
// Stage 2 of `run` (docs/run.md): partition the input into the planned clusters (partition.hpp:
// kd cells, weld, ghosts, chunk files; a split scan's components joined and selected), and refuse
// an input with no usable triangle before anything is written.
#include "partition.hpp"

namespace gravifix {

class RunReporter;
struct RunInput;

Partition partition_input(const RunInput& run, RunReporter& report);

}  // namespace gravifix
