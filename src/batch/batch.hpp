#pragma once
// The batch itself: every model of a folder diagnosed, then run, each by a child process, with
// records that let a rerun skip what is settled, and the summary files at the end. See
// docs/cli.md (batch) and docs/scale-out.md.
#include <ostream>

#include "batch/options.hpp"

namespace gravifix::batch {

/// Runs the batch `options` describe (resolved by complete_options). The summary's lines go to
/// `out`, notes to `err`; the progress display writes to stderr (batch/progress.hpp). Returns the
/// exit code: kOk, kNotClean when a model failed, 128 + the signal when interrupted. Throws
/// IoError for an input or output folder it cannot use, std::invalid_argument for a shard the
/// allocation cannot hold.
int run_batch(BatchOptions options, std::ostream& out, std::ostream& err);

}  // namespace gravifix::batch
