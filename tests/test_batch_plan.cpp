// The batch's shard assignment (src/batch/plan.cpp): longest processing time first over the
// models' planned costs, a pure function of the paths, the costs and the shard count.
#include <catch2/catch.hpp>

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

// The test binary does not link the CLI's objects: the plan and its hash are compiled in here.
#include "batch/hash.hpp"
#include "batch/plan.hpp"

using gravifix::batch::assign_shards;
using gravifix::batch::model_cost;
using gravifix::batch::PlanItem;

namespace {

std::vector<uint64_t> loads(const std::vector<PlanItem>& items, const std::vector<unsigned>& shard, unsigned n) {
  std::vector<uint64_t> load(n, 0);
  for (std::size_t i = 0; i < items.size(); ++i) load[shard[i]] += items[i].cost;
  return load;
}

// One 27M-face scan and a hundred 100K-face ones, the example.
std::vector<PlanItem> one_big_many_small() {
  std::vector<PlanItem> items = {{"big/scan27m.ply", model_cost(27000000)}};
  for (int i = 0; i < 100; ++i) items.push_back({"small/s" + std::to_string(i) + ".ply", model_cost(100000)});
  return items;
}

}  // namespace

TEST_CASE("shard plan: one big scan gets a shard to itself, the small ones share the rest evenly", "[batch_plan]") {
  const std::vector<PlanItem> items = one_big_many_small();
  const std::vector<unsigned> shard = assign_shards(items, 4);
  REQUIRE(shard.size() == items.size());
  // The big scan goes first, to shard 0, and nothing joins it: its 27M outweigh the 100 x 120K.
  CHECK(shard[0] == 0);
  for (std::size_t i = 1; i < items.size(); ++i) CHECK(shard[i] != 0);
  const std::vector<uint64_t> load = loads(items, shard, 4);
  // The three others take 34 (or 33) small ones each.
  for (unsigned s = 1; s < 4; ++s) {
    CHECK(load[s] >= 33 * model_cost(100000));
    CHECK(load[s] <= 34 * model_cost(100000));
  }
}

TEST_CASE("shard plan: no shard ends more than the largest item above the least loaded", "[batch_plan]") {
  std::vector<PlanItem> items;
  uint64_t x = 12345;
  for (int i = 0; i < 300; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;  // a fixed pseudo-random spread of sizes
    items.push_back({"m" + std::to_string(i) + ".ply", model_cost((x >> 33) % 3000000)});
  }
  const uint64_t largest = std::max_element(items.begin(), items.end(), [](auto& a, auto& b) { return a.cost < b.cost; })->cost;
  for (unsigned n : {1u, 2u, 3u, 7u, 16u, 64u}) {
    INFO("shards " << n);
    const std::vector<unsigned> shard = assign_shards(items, n);
    for (unsigned s : shard) CHECK(s < n);
    const std::vector<uint64_t> load = loads(items, shard, n);
    const auto [lo, hi] = std::minmax_element(load.begin(), load.end());
    CHECK(*hi - *lo <= largest);
    CHECK(std::accumulate(load.begin(), load.end(), uint64_t(0)) ==
          std::accumulate(items.begin(), items.end(), uint64_t(0), [](uint64_t t, auto& i) { return t + i.cost; }));
  }
}

TEST_CASE("shard plan: a pure function of paths, costs and N, whatever the order they come in", "[batch_plan]") {
  std::vector<PlanItem> items = one_big_many_small();
  const std::vector<unsigned> first = assign_shards(items, 5);
  CHECK(assign_shards(items, 5) == first);  // again: the same
  // Reversed input order: every path keeps its shard (equal costs are ordered by path, not position).
  std::vector<PlanItem> reversed(items.rbegin(), items.rend());
  const std::vector<unsigned> second = assign_shards(reversed, 5);
  for (std::size_t i = 0; i < items.size(); ++i) CHECK(second[items.size() - 1 - i] == first[i]);
  CHECK(gravifix::batch::plan_fingerprint(items, 5) == gravifix::batch::plan_fingerprint(reversed, 5));
  // Another N, or another cost, is another split: the fingerprint says so.
  CHECK(gravifix::batch::plan_fingerprint(items, 4) != gravifix::batch::plan_fingerprint(items, 5));
  items[7].cost += 1;
  CHECK(gravifix::batch::plan_fingerprint(items, 5) != gravifix::batch::plan_fingerprint(reversed, 5));
}

TEST_CASE("shard plan: equal costs go round the shards in path order, ties to the lowest index", "[batch_plan]") {
  const std::vector<PlanItem> items = {{"d.ply", 10}, {"b.ply", 10}, {"a.ply", 10}, {"c.ply", 10}, {"e.ply", 10}};
  // Sorted a, b, c, d, e; each to the least loaded, the lowest index among equals: 0 1 2 0 1.
  CHECK(assign_shards(items, 3) == std::vector<unsigned>{0, 1, 0, 2, 1});
  // More shards than models: each model alone, the last shards empty.
  CHECK(assign_shards(items, 8) == std::vector<unsigned>{3, 1, 0, 2, 4});
  CHECK(assign_shards(items, 1) == std::vector<unsigned>(5, 0));
  CHECK(assign_shards({}, 3).empty());
}

TEST_CASE("shard plan: costs, times and the suggested array size", "[batch_plan]") {
  CHECK(model_cost(0) == gravifix::batch::kModelOverheadFaces);  // an unreadable header still costs a model
  CHECK(model_cost(100) == gravifix::batch::kModelOverheadFaces + 100);
  CHECK(gravifix::batch::estimated_seconds(27000000) == Approx(1.0 + 27e6 * gravifix::batch::kSecondsPerFace));
  using gravifix::batch::suggested_shards;
  CHECK(suggested_shards(0, 0, 0) == 1);
  CHECK(suggested_shards(10, 600, 100) == 1);         // ten minutes in all: one task
  CHECK(suggested_shards(647, 144000, 300) == 40);    // 40 hours: tasks of an hour
  CHECK(suggested_shards(3, 30000, 20000) == 2);      // a 5.6-hour model: tasks that long
  CHECK(suggested_shards(2, 100000, 3600) == 2);      // never more tasks than models
}
