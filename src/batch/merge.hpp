#pragma once
// `gravifix merge [--out DIR] OUT_DIR...` joins the summaries of the shards of one batch
// (summary.shard-I-of-N.csv, in one shared OUT_DIR or in one folder per shard) into the
// summary.csv and summary.json an unsharded batch would have written: the same rows, sorted by
// path, the same columns and totals. Every shard must be there exactly once and finished (a plan
// without a summary is a task that did not end; exit 5), and every row must have been made with
// the same options.
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace gravifix::batch {

/// Merges the summaries found in `dirs` (at least one) into OUT/summary.csv and summary.json (OUT:
/// `out`, or the first of `dirs` when empty), without the timing columns unless `timings` and
/// every summary has them. The merged line and totals go to `log`. Returns kOk, or kIncomplete
/// with one line per missing or unfinished shard on `err` (nothing written). Throws InputError
/// for shards given twice, of different splits or options, IoError for a folder without summaries.
int merge_summaries(const std::vector<std::filesystem::path>& dirs, std::string out, bool timings,
                    std::ostream& log, std::ostream& err);

}  // namespace gravifix::batch
