#include "batch/plan.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "batch/hash.hpp"
#include "stream/ply_reader.hpp"

namespace gravifix::batch {

uint64_t model_cost(uint64_t faces) { return kModelOverheadFaces + faces; }

std::vector<unsigned> assign_shards(const std::vector<PlanItem>& items, unsigned shards) {
  std::vector<unsigned> shard(items.size(), 0);
  if (shards <= 1) return shard;
  std::vector<std::size_t> order(items.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (items[a].cost != items[b].cost) return items[a].cost > items[b].cost;
    return items[a].rel < items[b].rel;
  });
  std::vector<uint64_t> load(shards, 0);
  for (std::size_t i : order) {
    const auto least = std::min_element(load.begin(), load.end());  // the first of equal loads
    shard[i] = unsigned(least - load.begin());
    *least += items[i].cost;
  }
  return shard;
}

std::string plan_fingerprint(const std::vector<PlanItem>& items, unsigned shards) {
  std::vector<const PlanItem*> sorted;
  for (const auto& item : items) sorted.push_back(&item);
  std::sort(sorted.begin(), sorted.end(), [](const PlanItem* a, const PlanItem* b) { return a->rel < b->rel; });
  uint64_t hash = fnv1a64("shards=" + std::to_string(shards) + "\n");
  for (const PlanItem* item : sorted) hash = fnv1a64(item->rel + "\t" + std::to_string(item->cost) + "\n", hash);
  return hex64(hash);
}

double estimated_seconds(uint64_t faces) { return 1.0 + kSecondsPerFace * double(faces); }

unsigned suggested_shards(std::size_t models, double total_seconds, double longest_seconds) {
  if (models == 0) return 1;
  const double per_task = std::max(3600.0, longest_seconds);
  const double tasks = std::ceil(total_seconds / per_task);
  return unsigned(std::clamp<double>(tasks, 1, double(models)));
}

HeaderCounts read_header_counts(const std::string& path) {
  HeaderCounts counts;
  try {
    const PlyHeader header = read_ply_header(path);
    if (const PlyElement* v = header.element("vertex")) counts.vertices = v->count;
    if (const PlyElement* f = header.element("face")) counts.faces = f->count;
    counts.readable = true;
  } catch (const std::exception&) {
    // Unreadable, empty or not a PLY: it costs the fixed part, and its diagnosis says why.
  }
  return counts;
}

CollectionPlan plan_models(const std::vector<BatchModel>& models, unsigned shards) {
  CollectionPlan plan;
  std::vector<PlanItem> items;
  for (const BatchModel& m : models) {
    plan.counts.push_back(read_header_counts(m.input));
    items.push_back({m.rel, model_cost(plan.counts.back().faces)});
  }
  plan.shard = assign_shards(items, shards);
  plan.fingerprint = plan_fingerprint(items, shards);
  return plan;
}

}  // namespace gravifix::batch
