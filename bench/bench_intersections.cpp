// Self-intersection detection throughput: gravifix (Embree candidates + exact decision) against
// CGAL's Polygon_mesh_processing (does_self_intersect and self_intersections, parallel tag, Epick:
// exact predicates) on the same meshes in the same run. Usage: bench_intersections [--faces N] [--runs R]
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class F>
double median_seconds(int runs, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return median(t);
}

void run(const gravifix::IndexedMesh& m, int runs) {
  Mesh cm;
  std::vector<Mesh::Vertex_index> vid;
  for (std::size_t v = 0; v < m.vertex_count(); ++v)
    vid.push_back(cm.add_vertex(K::Point_3(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2])));
  std::size_t rejected = 0;
  for (std::size_t f = 0; f < m.face_count(); ++f)
    if (cm.add_face(vid[m.triangles[3 * f]], vid[m.triangles[3 * f + 1]], vid[m.triangles[3 * f + 2]]) ==
        Mesh::null_face())
      ++rejected;
  std::size_t g_pairs = 0, c_pairs = 0;
  bool c_found = false;
  const double g = median_seconds(runs, [&] { g_pairs = gravifix::find_self_intersections(m).pairs.size(); });
  const double any = median_seconds(
      runs, [&] { c_found = CGAL::Polygon_mesh_processing::does_self_intersect<CGAL::Parallel_if_available_tag>(cm); });
  const double all = median_seconds(runs, [&] {
    std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> out;
    CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(cm, std::back_inserter(out));
    c_pairs = out.size();
  });
  const double nf = static_cast<double>(m.face_count());
  std::printf("mesh: %zu faces (%zu not accepted by CGAL's Surface_mesh)\n", m.face_count(), rejected);
  std::printf("%-42s %9s %13s %7s\n", "method", "seconds", "triangles/s", "pairs");
  std::printf("%-42s %9.3f %13.0f %7zu\n", "gravifix find_self_intersections (all)", g, nf / g, g_pairs);
  std::printf("%-42s %9.3f %13.0f %7s\n", "CGAL does_self_intersect (parallel)", any, nf / any, c_found ? "yes" : "no");
  std::printf("%-42s %9.3f %13.0f %7zu\n", "CGAL self_intersections (parallel, all)", all, nf / all, c_pairs);
  std::printf("speed-up: %.2fx vs does_self_intersect, %.2fx vs self_intersections (medians of %d runs)\n", any / g,
              all / g, runs);
}

}  // namespace

int main(int argc, char** argv) {
  uint64_t faces = 4'000'000;
  int runs = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    if (a == "--faces") faces = std::stoull(argv[i + 1]);
    else if (a == "--runs") runs = std::stoi(argv[i + 1]);
  }
  auto opt = gravifix::scan_sample_options_for_faces(faces);
  opt.defects = false;
  for (int variant = 0; variant < 2; ++variant) {
    gravifix::IndexedMesh m = gravifix::make_scan_sample(opt);
    if (variant == 1) {
      // Intersections that keep the mesh manifold (CGAL's Surface_mesh refuses non-manifold
      // faces): 20 vertices pushed 2 mm sideways fold their umbrellas through their neighbours.
      for (std::size_t k = 0; k < 20; ++k) {
        const std::size_t v = (k * 7919 + 13) * (m.vertex_count() / 20 / 7919 + 1) % m.vertex_count();
        m.positions[3 * v] += 2.0;
      }
    }
    std::printf("\n%s\n", variant == 0 ? "intersection-free sample: every candidate pair must be decided"
                                       : "sample with 20 folded vertices");
    run(m, runs);
  }
  return 0;
}
