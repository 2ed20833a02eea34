#pragma once
// One model's row of the batch's table: what the model was (its diagnosis), what happened to it
// (outcome, cause, reason), the run's status string, and what the outcome was decided for (input
// hash, options). The same row, written as CSV, is the model's record (OUT_DIR/<model>/.batch-row.csv)
// that lets a rerun skip it, a line of summary.csv, and what `gravifix merge` reads back from shard
// summaries. The status-string fields become columns (`status_v`, `status_l100k`, ...) derived from
// the status string by parse_status_string; they are never read back, the string is.
#include <cstdint>
#include <string>
#include <vector>

namespace gravifix::batch {

struct BatchRow {
  std::string path;     // relative to IN_DIR, '/'-separated: the row's key
  std::string outcome;  // "done", "skipped" or "failed"
  std::string cause;    // one word for scripts (docs/cli.md): partial, point_cloud, unreadable, ...
  std::string reason;   // for people
  // From the diagnosis, as `gravifix diagnose --csv` gives them (empty when the file was unreadable).
  std::string encoding, vertices, faces, colour, point_cloud, shells, needs_cleaning;
  std::string welded_shells;  // record only (not a summary column): what the shell skip rule counts
  std::string status;   // the run's GFX1 status string (done rows)
  uint64_t input_bytes = 0;
  std::string input_hash;  // FNV-1a 64 of the whole input file, 16 hex digits
  std::string options;     // the options that decide outputs and outcome (batch/options.cpp)
  uint64_t run_memory = 0;  // the --memory-budget its run was given: the run's clusters follow it
  int64_t input_mtime_ns = 0;  // record only: with input_bytes, a rerun's quick check of the input
  // Vary from run to run, so they are last and `--no-timings` leaves them out.
  double diagnose_seconds = 0, run_seconds = 0;
};

/// Which columns a table has: summary files have neither extra, a record has both.
struct RowColumns {
  bool timings = true;
  bool record_fields = false;
};

/// Header and one line per row. Rows are written in the order given.
std::string rows_csv(const std::vector<BatchRow>& rows, RowColumns columns);

/// Reads rows written by rows_csv (any column set; unknown columns such as the status fields are
/// ignored). Throws InputError naming `source` for a table without a `path` or `outcome` column.
std::vector<BatchRow> parse_rows_csv(const std::string& text, const std::string& source);

/// The counts at the end of a batch, from the rows alone (so a merge recomputes them exactly).
/// Each model is in one of: unreadable, point cloud, too many shells, no colour (when required),
/// usable, in that order of precedence; usable ones are counted further.
struct BatchTotals {
  uint64_t models = 0, done = 0, skipped = 0, failed = 0;
  uint64_t unreadable = 0, point_clouds = 0, too_many_shells = 0, no_colour = 0, usable = 0;
  uint64_t needed_cleaning = 0, fixed = 0, partial = 0, usable_failed = 0, simplified = 0;
};

BatchTotals batch_totals(const std::vector<BatchRow>& rows);
std::string totals_text(const BatchTotals& totals);

/// {"options": ..., "models": [...], "totals": {...}} with the summary's columns.
std::string rows_json(const std::vector<BatchRow>& rows, const std::string& options, bool timings);

/// Sorts by path, the order of every summary.
void sort_rows(std::vector<BatchRow>& rows);

}  // namespace gravifix::batch
