#pragma once
// The models of a batch and their folders. Model `sub/scan.ply` of IN_DIR gets the folder
// OUT_DIR/sub/scan/, which always holds what the model's current row says: the run's outputs and
// its captured stderr, and the row itself as `.batch-row.csv` (its record) once the outcome is
// settled (done, skipped, or an input that cannot be read). A rerun reuses the record when the
// input and the options are unchanged; a run that failed (crash, time limit, error) leaves no
// record, so the next batch tries it again.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "batch/row.hpp"

namespace gravifix::batch {

struct BatchModel {
  std::string rel;         // path relative to IN_DIR, '/'-separated ("sub/scan.ply")
  std::string input;       // IN_DIR/rel
  std::string folder;      // OUT_DIR/sub/scan
  std::string stem;        // "scan": the run names its outputs after it
  uint64_t bytes = 0;
  int64_t mtime_ns = 0;
  std::string hash;        // FNV-1a of the file, hex; empty until input_hash() computed it
  std::string clashes_with;  // another model with the same folder (scan.ply and scan.PLY)
};

/// Every *.ply, *.stl and *.obj (any case; stream/mesh_formats.hpp) under `in_dir`, recursively,
/// sorted by relative path, leaving out `out_dir` when it lies inside `in_dir` (outputs are not
/// inputs on a rerun).
std::vector<BatchModel> find_models(const std::filesystem::path& in_dir, const std::filesystem::path& out_dir);

/// The file's hash, computed on first use. Throws IoError.
const std::string& input_hash(BatchModel& model);

/// The model's record when it was made for these run options (run_options_text) and this input: same size and
/// modification time, or else (or with `rehash`) the same hash; for a done model, also with the
/// memory its run would be given now (`memory_budget`: the run's clusters, so its output bytes,
/// follow its budget). The record is rewritten when only the time differed (a copied or touched
/// file), so the next quick check succeeds.
std::optional<BatchRow> reusable_record(BatchModel& model, const std::string& run_options, bool rehash,
                                        uint64_t memory_budget);

/// Rewrites the model's record alone (atomically), leaving its outputs as they are.
void write_record(const BatchModel& model, const BatchRow& row);

/// A row for the model with its input's size, hash and time filled in.
BatchRow new_row(BatchModel& model, const std::string& options);

/// Makes the model folder hold `row`: removes the files there (not subfolders: they are other
/// models'), moves in the files of `staged` (a finished run's folder; every file when `all_staged`,
/// else only the captured *.stderr), and writes the record when `settled`. Each move is a rename
/// and the record is written last, atomically: a batch killed in between leaves no record, so the
/// model is redone.
void publish_model(const BatchModel& model, const BatchRow& row, bool settled,
                   const std::filesystem::path& staged = {}, bool all_staged = false);

}  // namespace gravifix::batch
