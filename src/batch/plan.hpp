#pragma once
// Which shard does which model, and what each model will cost: the batch's plan. The assignment is
// a pure function of the models (relative path and header face count) and the shard count, so
// every array task of one submission, and a rerun of one index, computes the same split without
// talking to the others. See docs/scale-out.md (the cost-balanced assignment).
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "batch/models.hpp"

namespace gravifix::batch {

struct PlanItem {
  std::string rel;     // relative path, '/'-separated: the tie-break
  uint64_t cost = 0;   // model_cost of its header's faces
};

/// What a model costs the shard that takes it, in face units: its faces plus a fixed part for
/// the two child processes, the header and the record (kModelOverheadFaces), so a hundred tiny
/// files are not free. A model whose header cannot be read costs the fixed part alone.
inline constexpr uint64_t kModelOverheadFaces = 20000;
uint64_t model_cost(uint64_t faces);

/// Shard (0..shards-1) of every item, in the items' order: longest processing time first. Items
/// are taken by cost, highest first, equal costs by path; each goes to the shard with the least
/// cost so far, equal loads to the lowest index. No shard ends more than the largest single item
/// above the least-loaded one.
std::vector<unsigned> assign_shards(const std::vector<PlanItem>& items, unsigned shards);

/// 16 hex digits naming the assignment's inputs (every path and cost, and the shard count): shards
/// that wrote the same fingerprint split the same collection the same way.
std::string plan_fingerprint(const std::vector<PlanItem>& items, unsigned shards);

/// Estimated wall time of diagnose + run for a model of `faces` faces on two cores: a fixed second
/// for the two processes plus kSecondsPerFace a face (docs/benchmarks.md: 27M faces in 140 s).
inline constexpr double kSecondsPerFace = 5.2e-6;
double estimated_seconds(uint64_t faces);

/// The job array size suggested for a collection of `models` models whose estimated times add up
/// to `total_seconds`, the longest being `longest_seconds`: tasks of about an hour, or of the
/// longest model when that is longer (one task cannot split a model), never more than the models.
unsigned suggested_shards(std::size_t models, double total_seconds, double longest_seconds);

/// What a model's header declares; all zero (and not readable) when the header cannot be read, which
/// the model's diagnosis then reports.
struct HeaderCounts {
  uint64_t vertices = 0, faces = 0;
  bool readable = false;
};
HeaderCounts read_header_counts(const std::string& path);

/// The collection's split into `shards`: every model's header counts and shard, and the fingerprint.
struct CollectionPlan {
  std::vector<HeaderCounts> counts;
  std::vector<unsigned> shard;
  std::string fingerprint;
};
CollectionPlan plan_models(const std::vector<BatchModel>& models, unsigned shards);

struct BatchOptions;
/// `gravifix batch --plan IN_DIR`: one line per model (faces, vertices, planned peak at the budget,
/// estimated time, shard), then the suggested array size and per-task memory, on `out`. Reads
/// headers only; runs nothing, writes nothing. Returns kNotClean when a model is over the budget.
int print_batch_plan(const BatchOptions& options, std::ostream& out);

}  // namespace gravifix::batch
