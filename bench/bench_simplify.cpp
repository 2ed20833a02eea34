// Simplification side by side: gravifix's QEM half-edge collapse, OpenMesh's Decimater
// (ModQuadric + ModNormalFlipping, also a half-edge collapse), meshoptimizer's
// meshopt_simplify (keeps original vertices too) and CGAL's Lindstrom-Turk (full edge collapses
// to new positions; built when CGAL is found), on the same clean input and the same target
// vertex count. One peer per process (--peer), so peak RSS is the peer's own; bench/simplify_peers.sh
// runs them all. Error: `compare` (symmetric, % of the input's bounding-box diagonal).
// Usage: bench_simplify --peer gravifix|openmesh|meshopt|cgal --input FILE.ply | --faces N  --target V
//        [--as-is 1]
// --as-is 1 takes an input that is already clean without cleaning it, so that the peak RSS is the
// reader's and the peer's only (cleaning's freed memory stays in the process: the heap policy).
#include <meshoptimizer.h>
#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "openmesh_decimate.hpp"
#if defined(GRAVIFIX_BENCH_CGAL)
#include "cgal_lt_simplify.hpp"
#endif
#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "sample/scan_sample.hpp"
#include "core/memory.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/ply_reader.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// CPU seconds of the whole process (every thread): on a shared machine the wall time of a run
// depends on the others' load, its CPU time much less.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double peak_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;
}

gravifix::IndexedMesh compact(const gravifix::IndexedMesh& in, const std::vector<uint32_t>& tris) {
  gravifix::IndexedMesh out;
  std::vector<uint32_t> id(in.vertex_count(), UINT32_MAX);
  for (uint32_t v : tris)
    if (id[v] == UINT32_MAX) {
      id[v] = static_cast<uint32_t>(out.positions.size() / 3);
      out.positions.insert(out.positions.end(), &in.positions[3 * std::size_t(v)], &in.positions[3 * std::size_t(v)] + 3);
    }
  for (uint32_t v : tris) out.triangles.push_back(id[v]);
  return out;
}

gravifix::IndexedMesh run_openmesh(const gravifix::IndexedMesh& in, uint64_t target) {
  OMesh m;
  std::vector<OMesh::VertexHandle> vh;
  for (std::size_t v = 0; v < in.vertex_count(); ++v)
    vh.push_back(m.add_vertex(OMesh::Point(float(in.positions[3 * v]), float(in.positions[3 * v + 1]),
                                           float(in.positions[3 * v + 2]))));
  for (std::size_t f = 0; f < in.face_count(); ++f)
    m.add_face(vh[in.triangles[3 * f]], vh[in.triangles[3 * f + 1]], vh[in.triangles[3 * f + 2]]);
  openmesh_decimate(m, target);
  gravifix::IndexedMesh out;
  for (auto v : m.vertices()) {
    const auto p = m.point(v);
    out.positions.insert(out.positions.end(), {double(p[0]), double(p[1]), double(p[2])});
  }
  for (auto f : m.faces())
    for (auto v : m.fv_range(f)) out.triangles.push_back(static_cast<uint32_t>(v.idx()));
  return out;
}

gravifix::IndexedMesh run_meshopt(const gravifix::IndexedMesh& in, uint64_t target) {
  std::vector<float> pos(in.positions.begin(), in.positions.end());
  std::vector<uint32_t> out(in.triangles.size());
  // meshopt_simplify takes an index count: search the index target that lands on the vertex
  // target (vertices ~ faces / 2 on a closed surface; a few rounds of correction).
  double ratio = double(target) / in.vertex_count();
  gravifix::IndexedMesh best;
  int round = 0;
  double first_round_s = 0;
  for (; round < 4; ++round) {
    const auto t0 = Clock::now();
    const std::size_t idx_target = std::max<std::size_t>(3, std::size_t(in.triangles.size() * ratio) / 3 * 3);
    const std::size_t n = meshopt_simplify(out.data(), in.triangles.data(), in.triangles.size(), pos.data(),
                                           in.vertex_count(), 3 * sizeof(float), idx_target, 1.0f, 0, nullptr);
    if (round == 0) first_round_s = std::chrono::duration<double>(Clock::now() - t0).count();
    best = compact(in, std::vector<uint32_t>(out.begin(), out.begin() + n));
    const double got = double(best.vertex_count());
    if (std::abs(got - target) < 0.005 * target) break;
    ratio *= target / got;
  }
  std::printf("meshopt   %d calls of meshopt_simplify to land on the vertex target; the first took %.4f s\n",
              std::min(round + 1, 4), first_round_s);
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::string peer = "gravifix", input;
  uint64_t faces = 0, target = 100000;
  bool as_is = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--peer") peer = argv[i + 1];
    else if (a == "--input") input = argv[i + 1];
    else if (a == "--faces") faces = std::stoull(argv[i + 1]);
    else if (a == "--target") target = std::stoull(argv[i + 1]);
    else if (a == "--as-is") as_is = std::string(argv[i + 1]) == "1";
  }
  gravifix::keep_freed_heap_memory();  // as the CLI command does (every peer alike)
  gravifix::IndexedMesh in;
  if (!input.empty()) {
    in = as_is ? gravifix::read_ply(input).mesh
               : gravifix::clean_mesh(gravifix::read_ply(input).mesh).mesh;  // peers need a clean manifold
  } else {
    auto o = gravifix::scan_sample_options_for_faces(faces ? faces : 4'000'000);
    o.defects = false;
    in = gravifix::make_scan_sample(o);
  }
  in.colors.clear();
  const double rss_in = peak_mib();
  const auto t0 = Clock::now();
  const double cpu0 = cpu_seconds();
  gravifix::IndexedMesh out;
  if (peer == "gravifix") {
    gravifix::SimplifyOptions so;
    so.targets = {target};
    auto r = gravifix::simplify_mesh(in, so);
    std::printf("gravifix  setup %.2f s, simplify %.2f s, passes %llu, evaluations %llu, collapses %llu\n", r.setup_seconds,
                r.seconds, static_cast<unsigned long long>(r.passes), static_cast<unsigned long long>(r.evaluations),
                static_cast<unsigned long long>(r.collapses));
    if (!r.levels.empty()) out = std::move(r.levels[0].mesh);
  } else if (peer == "openmesh") {
    out = run_openmesh(in, target);
  } else if (peer == "meshopt") {
    out = run_meshopt(in, target);
#if defined(GRAVIFIX_BENCH_CGAL)
  } else if (peer == "cgal") {
    out = cgal_lindstrom_turk(in, target);
#endif
  } else {
    std::fprintf(stderr, "unknown peer %s\n", peer.c_str());
    return 1;
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;
  const double rss = peak_mib();
  const auto c = gravifix::compare_surfaces(in, out);
  const auto d = gravifix::diagnose_mesh(out);
  const auto si = gravifix::find_self_intersections(out).pairs.size();
  const bool manifold = d.nonmanifold_edges == 0 && d.nonmanifold_vertices == 0 && d.degenerate_faces == 0;
  std::printf("%-9s in %zu tris -> %zu vertices (target %llu): %.4f s, %.0f tris/s, peak RSS %.0f MiB (input alone %.0f), "
              "max err %.4f %%, mean err %.5f %%, manifold %s, intersecting pairs %zu, boundary loops %llu -> %llu, cpu %.4f s\n",
              peer.c_str(), in.face_count(), out.vertex_count(), static_cast<unsigned long long>(target), s,
              in.face_count() / s, rss, rss_in, 100 * c.hausdorff / c.diagonal_a,
              100 * std::max(c.a_to_b.mean, c.b_to_a.mean) / c.diagonal_a, manifold ? "yes" : "no", si,
              static_cast<unsigned long long>(gravifix::diagnose_mesh(in).boundary_loops),
              static_cast<unsigned long long>(d.boundary_loops), cpu);
  return 0;
}
