// Thin closed plates (make_thin_plate: the shape of a thin sherd) simplified to 1/4, 1/10, 1/30
// and 1/100 of their vertices, two ways in one process: simplify_mesh alone (what `simplify` did
// before the intersection guard) and simplify_guarded (the guarded reruns where collapses made
// crossings). Per plate and level: intersecting pairs, max error (% of the diagonal, symmetric
// Hausdorff against the plate) and the time of each way. The unguarded levels are measured as
// they come, before any repair. Times: simplify_mesh plus the search of its levels (which the
// level check does anyway), against simplify_guarded (its searches and reruns).
// Usage: thin_plates [--seeds N] [--n 120]
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/guarded_simplify.hpp"
#include "simplify/qem_simplify.hpp"

int main(int argc, char** argv) {
  uint32_t seeds = 8, n = 120;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seeds") seeds = static_cast<uint32_t>(std::stoul(argv[i + 1]));
    if (a == "--n") n = static_cast<uint32_t>(std::stoul(argv[i + 1]));
  }
  using Clock = std::chrono::steady_clock;
  const double thickness[3] = {0.002, 0.005, 0.02};
  std::printf("seed thickness level | unguarded: pairs max%% | guarded: pairs max%% | seconds unguarded guarded\n");
  for (uint32_t seed = 1; seed <= seeds; ++seed) {
    const double t = thickness[seed % 3];
    const gravifix::IndexedMesh m = gravifix::make_thin_plate(n, t, seed);
    gravifix::SimplifyOptions so;
    const uint64_t v = m.vertex_count();
    so.targets = {v / 4, v / 10, v / 30, v / 100};
    auto t0 = Clock::now();
    const gravifix::SimplifyResult plain = gravifix::simplify_mesh(m, so);
    std::vector<std::size_t> plain_pairs;  // the search every level gets anyway (the level check)
    for (const auto& l : plain.levels) plain_pairs.push_back(gravifix::find_self_intersections(l.mesh).pairs.size());
    const double s_plain = std::chrono::duration<double>(Clock::now() - t0).count();
    t0 = Clock::now();
    const gravifix::SimplifyResult guarded = gravifix::simplify_guarded(m, so);
    const double s_guarded = std::chrono::duration<double>(Clock::now() - t0).count();
    const gravifix::SurfaceComparer ref(m);
    for (std::size_t i = 0; i < plain.levels.size() && i < guarded.levels.size(); ++i) {
      const auto& a = plain.levels[i];
      const auto& b = guarded.levels[i];
      const auto ca = ref.compare(a.mesh), cb = ref.compare(b.mesh);
      std::printf("%4u %9.3f %5llu | %9zu %7.4f | %7zu %7.4f | %.3f %.3f\n", seed, t,
                  static_cast<unsigned long long>(a.target), plain_pairs[i],
                  100 * ca.hausdorff / ca.diagonal_a, gravifix::find_self_intersections(b.mesh).pairs.size(),
                  100 * cb.hausdorff / cb.diagonal_a, s_plain, s_guarded);
    }
  }
  return 0;
}
