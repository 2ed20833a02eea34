// Tests for src/pipeline/concurrent_union_find: unions from many threads at once end with the
// roots the serial union-find gives (each set's lowest id), whatever the order.
#include <tbb/parallel_for.h>

#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "mesh/union_find.hpp"
#include "pipeline/concurrent_union_find.hpp"

TEST_CASE("concurrent union-find: parallel unions give the serial roots", "[run][union_find]") {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const uint32_t n = 200000;
    std::mt19937 rng(seed);
    // Few long chains and many small sets: both the contention and the path lengths matter.
    std::uniform_int_distribution<uint32_t> any(0, n - 1), near(0, 40);
    std::vector<std::pair<uint32_t, uint32_t>> edges;
    for (uint32_t i = 0; i < n / 2; ++i) {
      const uint32_t a = any(rng);
      edges.push_back({a, seed == 3 ? any(rng) : std::min(n - 1, a + near(rng))});
    }
    gravifix::UnionFind serial(n);
    for (const auto& [a, b] : edges) serial.unite(a, b);
    gravifix::ConcurrentUnionFind concurrent(n);
    tbb::parallel_for(std::size_t(0), edges.size(), [&](std::size_t i) { concurrent.unite(edges[i].first, edges[i].second); });
    uint32_t differ = 0, sets = 0;
    for (uint32_t v = 0; v < n; ++v) {
      differ += serial.find(v) != concurrent.find(v);
      sets += concurrent.find(v) == v;
    }
    CHECK(differ == 0);
    CHECK(sets > 1);
    CHECK(sets < n);
  }
}
