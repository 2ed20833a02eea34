// IdRank: the bitmap renumbering of vertex ids that cluster_stage and level_error use.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "pipeline/id_rank.hpp"

TEST_CASE("id rank: ids ascending and each id's number as by sorting and binary search", "[run]") {
  uint64_t state = 12345;
  auto next = [&state] { return state = state * 6364136223846793005ull + 1442695040888963407ull; };
  for (const uint32_t lo : {0u, 63u, 64u, 1000000u, 4294967000u})
    for (const std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(5000)}) {
      const uint32_t span = lo > 4294967000u - 1 ? 290u : 100000u;  // stays below 2^32
      std::vector<uint32_t> v(n);
      for (auto& x : v) x = lo + static_cast<uint32_t>((next() >> 33) % span);
      v.push_back(lo);  // the range's ends are ids too
      uint32_t mn = *std::min_element(v.begin(), v.end()), mx = *std::max_element(v.begin(), v.end());
      gravifix::IdRank rank(mn, mx);
      for (uint32_t x : v) rank.mark(x);
      rank.finish();
      std::vector<uint32_t> sorted = v;
      std::sort(sorted.begin(), sorted.end());
      sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
      INFO("lo " << lo << ", " << n << " ids");
      CHECK(rank.size() == sorted.size());
      CHECK(rank.ids() == sorted);
      for (uint32_t x : v) REQUIRE(rank(x) == std::lower_bound(sorted.begin(), sorted.end(), x) - sorted.begin());
    }
  gravifix::IdRank empty(1, 0);
  empty.finish();
  CHECK(empty.size() == 0);
  CHECK(empty.ids().empty());
}
