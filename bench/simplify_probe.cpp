// Where a simplification level's error sits: simplifies one mesh (a clean PLY, cleaned first with
// --clean, or the generated scan sample with --faces N) to the given targets, prints each level's
// error (`compare`: symmetric Hausdorff, larger mean, % of the input's diagonal), and with --top N
// the N input samples (vertices and face centroids) farthest from the smallest level.
// --time-only stops after the simplification. --meshopt runs meshopt_simplify instead (one target); --watch K1,K2 prints the distance of those samples.
// --parallel-from N sets SimplifyOptions::parallel_from_vertices (0: every pass parallel).
// Usage: simplify_probe (--input FILE.ply [--clean] | --faces N) --targets T1,T2,... [--top N] [--meshopt]
//        [--watch K1,...] [--greedy] [--parallel-from N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "core/memory.hpp"
#include "mesh/clean.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/ply_reader.hpp"

int main(int argc, char** argv) {
  std::string input, targets_text = "10000";
  bool clean = false, meshopt = false, time_only = false;
  uint64_t faces = 0, top = 0;
  std::vector<std::size_t> watch;  // sample ids (vertex id, or vertex count + face id) to report
  gravifix::keep_freed_heap_memory();  // the heap policy of `gravifix simplify` and bench_simplify
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--clean") clean = true;
    else if (a == "--meshopt") meshopt = true;
    else if (a == "--time-only") time_only = true;
    else if (a == "--greedy") {}
    else if (i + 1 < argc && a == "--input") input = argv[++i];
    else if (i + 1 < argc && a == "--faces") faces = std::stoull(argv[++i]);
    else if (i + 1 < argc && a == "--targets") targets_text = argv[++i];
    else if (i + 1 < argc && a == "--top") top = std::stoull(argv[++i]);
    else if (i + 1 < argc && a == "--watch") {
      std::stringstream ws(argv[++i]);
      for (std::string t; std::getline(ws, t, ',');) watch.push_back(std::stoull(t));
    }
  }
  gravifix::IndexedMesh in;
  if (!input.empty()) {
    in = gravifix::read_ply(input).mesh;
    if (clean) in = gravifix::clean_mesh(in).mesh;
  } else {
    auto o = gravifix::scan_sample_options_for_faces(faces ? faces : 4'000'000);
    o.defects = false;
    in = gravifix::make_scan_sample(o);
  }
  gravifix::SimplifyOptions so;
  for (int i = 1; i < argc; ++i) {  // --greedy may be the last argument
    const std::string a = argv[i];
    if (a == "--greedy") so.order = gravifix::SimplifyOrder::greedy;
    if (i + 1 == argc) break;
    if (a == "--boundary-weight") so.boundary_weight = std::stod(argv[i + 1]);
    if (a == "--parallel-from") so.parallel_from_vertices = std::stoull(argv[i + 1]);
  }
  std::stringstream ss(targets_text);
  // A target below 1 is a fraction of the input's vertex count.
  for (std::string t; std::getline(ss, t, ',');) {
    const double x = std::stod(t);
    so.targets.push_back(x < 1 ? uint64_t(x * in.vertex_count()) : uint64_t(x));
  }
  const auto t0 = std::chrono::steady_clock::now();
  gravifix::SimplifyResult r;
  if (meshopt) {
    // meshopt_simplify to the single target (index target corrected as in bench_simplify).
    std::vector<float> pos(in.positions.begin(), in.positions.end());
    std::vector<uint32_t> out(in.triangles.size());
    const uint64_t target = so.targets[0];
    double ratio = double(target) / in.vertex_count();
    gravifix::SimplifyLevel level;
    for (int round = 0; round < 4; ++round) {
      const std::size_t idx = std::max<std::size_t>(3, std::size_t(in.triangles.size() * ratio) / 3 * 3);
      const std::size_t n = meshopt_simplify(out.data(), in.triangles.data(), in.triangles.size(), pos.data(),
                                             in.vertex_count(), 3 * sizeof(float), idx, 1.0f, 0, nullptr);
      gravifix::IndexedMesh m;
      std::vector<uint32_t> id(in.vertex_count(), UINT32_MAX);
      for (std::size_t i = 0; i < n; ++i) {
        const uint32_t v = out[i];
        if (id[v] == UINT32_MAX) {
          id[v] = uint32_t(m.positions.size() / 3);
          m.positions.insert(m.positions.end(), &in.positions[3 * v], &in.positions[3 * v] + 3);
        }
        m.triangles.push_back(id[v]);
      }
      level.mesh = std::move(m);
      const double got = double(level.mesh.vertex_count());
      if (std::abs(got - target) < 0.005 * target) break;
      ratio *= target / got;
    }
    level.target = target;
    level.vertices = level.mesh.vertex_count();
    level.reached = true;
    r.levels.push_back(std::move(level));
  } else {
    r = gravifix::simplify_mesh(in, so);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("input %zu vertices %zu faces; simplify %.3f s (setup %.3f), passes %llu, collapses %llu, evaluations %llu, "
              "rejected: link %llu normal %llu needle %llu boundary %llu boundary_loop %llu intersection %llu; guarded faces %llu\n",
              in.vertex_count(), in.face_count(), s, r.setup_seconds, (unsigned long long)r.passes,
              (unsigned long long)r.collapses, (unsigned long long)r.evaluations,
              (unsigned long long)r.rejections.link, (unsigned long long)r.rejections.normal,
              (unsigned long long)r.rejections.needle, (unsigned long long)r.rejections.boundary,
              (unsigned long long)r.rejections.boundary_loop, (unsigned long long)r.rejections.intersection,
              (unsigned long long)r.guarded_faces);
  for (const auto& l : r.levels) {  // FNV-1a of each level's faces and provenance: same output, same hash
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](uint32_t x) {
      for (int k = 0; k < 4; ++k) h = (h ^ ((x >> (8 * k)) & 0xff)) * 1099511628211ull;
    };
    for (uint32_t x : l.mesh.triangles) mix(x);
    for (uint32_t x : l.original_index) mix(x);
    std::printf("level %llu: hash %016llx\n", (unsigned long long)l.target, (unsigned long long)h);
  }
  if (time_only) return 0;
  for (const auto& l : r.levels) {
    const auto c = gravifix::compare_surfaces(in, l.mesh);
    std::printf("level %llu: %llu vertices, max %.4f %% (A->B %.4f, B->A %.4f), mean %.6f %%, reached %d\n",
                (unsigned long long)l.target, (unsigned long long)l.vertices, 100 * c.hausdorff / c.diagonal_a,
                100 * c.a_to_b.max / c.diagonal_a, 100 * c.b_to_a.max / c.diagonal_a,
                100 * std::max(c.a_to_b.mean, c.b_to_a.mean) / c.diagonal_a, int(l.reached));
  }
  if ((top || !watch.empty()) && !r.levels.empty()) {
    const auto& l = r.levels.back();
    const auto c = gravifix::compare_surfaces(in, l.mesh);
    std::vector<double> pts(in.positions);
    for (std::size_t f = 0; f < in.face_count(); ++f)
      for (int k = 0; k < 3; ++k) {
        double s3 = 0;
        for (int j = 0; j < 3; ++j) s3 += in.positions[3 * in.triangles[3 * f + j] + k];
        pts.push_back(s3 / 3);
      }
    const auto d = gravifix::distances_to_surface(l.mesh, pts);
    std::vector<std::size_t> order(d.size());
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + std::min<std::size_t>(top, order.size()), order.end(),
                      [&](std::size_t a, std::size_t b) { return d[a] > d[b]; });
    for (std::size_t i = 0; i < std::min<std::size_t>(top, order.size()); ++i) {
      const std::size_t k = order[i];
      const bool is_v = k < in.vertex_count();
      std::printf("  %s %zu at (%.6f %.6f %.6f): %.4f %%\n", is_v ? "vertex" : "centroid of face",
                  is_v ? k : k - in.vertex_count(), pts[3 * k], pts[3 * k + 1], pts[3 * k + 2],
                  100 * d[k] / c.diagonal_a);
    }
    for (std::size_t k : watch)
      if (k < d.size()) std::printf("  watched sample %zu: %.4f %%\n", k, 100 * d[k] / c.diagonal_a);
  }
  return 0;
}
