// KdCells: the exact shortcuts of the partition (a cell lookup from a hint, the ghost cells of an
// owned face from its cell's solo box) against the plain walks.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "pipeline/kd_cells.hpp"

TEST_CASE("kd cells: hinted lookups and owned-face reach equal the plain walks", "[run]") {
  uint64_t state = 99;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(1ull << 53);
  };
  for (const uint32_t cells : {1u, 2u, 7u, 39u}) {
    INFO(cells << " cells");
    std::vector<double> sample;
    gravifix::Box3 bounds;
    for (int i = 0; i < 4000; ++i) {
      const double p[3] = {uniform() * 4, uniform() * 2, uniform() * 0.1};
      sample.insert(sample.end(), p, p + 3);
      bounds.add(p);
    }
    gravifix::KdCells kd(sample, cells, bounds);
    // Faces: small boxes around random centres, owned by the centre's cell; some boxes are large.
    std::vector<gravifix::Box3> boxes;
    std::vector<uint32_t> owner;
    std::vector<gravifix::Box3> extent(kd.cell_count());
    for (int i = 0; i < 20000; ++i) {
      const double c[3] = {uniform() * 4, uniform() * 2, uniform() * 0.1};
      const double r = i % 500 == 0 ? 0.3 : 0.01 * uniform();
      gravifix::Box3 b;
      const double lo[3] = {c[0] - r, c[1] - r, c[2] - r}, hi[3] = {c[0] + r, c[1] + r, c[2] + r};
      b.add(lo), b.add(hi);
      const uint32_t o = kd.cell_of(c);
      REQUIRE(kd.cell_of(c, owner.empty() ? 0 : owner.back()) == o);
      for (uint32_t h = 0; h < kd.cell_count(); h += 5) REQUIRE(kd.cell_of(c, h) == o);
      boxes.push_back(b);
      owner.push_back(o);
      extent[o].add(b);
    }
    // Points on the splits go up, with or without a hint.
    for (double x : {0.0, 1.0, 2.0, 3.0, 4.0}) {
      const double p[3] = {x, 1.0, 0.05};
      for (uint32_t h = 0; h < kd.cell_count(); ++h) CHECK(kd.cell_of(p, h) == kd.cell_of(p));
    }
    kd.set_reach(extent);
    std::vector<uint32_t> a, b;
    std::size_t solo = 0;
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      kd.cells_reaching(boxes[i], a);
      kd.cells_reaching_owned(boxes[i], owner[i], b);
      REQUIRE(a == b);
      solo += kd.in_solo(boxes[i], owner[i]);
    }
    if (cells > 1) CHECK(solo > boxes.size() / 5);  // the shortcut is taken, and agrees
  }
}
