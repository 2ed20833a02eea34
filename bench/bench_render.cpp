// The renderer's cost (docs/benchmarks.md, *Pictures and report pages*): a 1M-vertex level (a PLY, or the built-in
// sample at about 2M faces) drawn in one principal view at 1024x768: the Embree scene, the rays,
// the shading, the PNG, and one heat map's distances against the same mesh. Median of 5 rounds.
// Usage: bench_render [--input LEVEL.ply | --faces N] [--size 1024x768] [--rounds 5] [--threads N]
#include <sys/resource.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <cstdio>
#include <string>
#include <vector>

#include "sample/scan_sample.hpp"
#include "mesh/surface_distance.hpp"
#include "report/heat_map.hpp"
#include "report/png_file.hpp"
#include "report/render.hpp"
#include "report/views.hpp"
#include "stream/ply_reader.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU seconds of the process (every thread): on a loaded machine the wall time measures the
// neighbours too, the CPU time only this work.
double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace gravifix;
  using namespace gravifix::report;
  std::string input;
  uint64_t faces = 2000000;
  int width = 1024, height = 768, rounds = 5, threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--input") input = v;
    else if (a == "--faces") faces = std::stoull(v);
    else if (a == "--size") std::sscanf(v.c_str(), "%dx%d", &width, &height);
    else if (a == "--rounds") rounds = std::stoi(v);
    else if (a == "--threads") threads = std::stoi(v);
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  const IndexedMesh mesh = input.empty() ? make_scan_sample(scan_sample_options_for_faces(faces)) : read_ply(input).mesh;
  const View view = principal_views(mesh, width, height)[1];
  std::vector<double> build, trace, paint, png, heat, cpu, build_cpu, trace_cpu;
  const std::string out = "/tmp/bench_render.png";
  for (int r = 0; r < rounds; ++r) {
    const double c0 = cpu_seconds();
    auto t = Clock::now();
    RenderScene scene(mesh);
    build.push_back(since(t));
    build_cpu.push_back(cpu_seconds() - c0);
    t = Clock::now();
    const Hits h = scene.trace(view, width, height);
    trace.push_back(since(t));
    trace_cpu.push_back(cpu_seconds() - c0 - build_cpu.back());
    t = Clock::now();
    const Image img = shade(h, mesh, view, Paint{});
    paint.push_back(since(t));
    t = Clock::now();
    write_png(out, img);
    png.push_back(since(t));
    cpu.push_back(cpu_seconds() - c0);
    if (r == 0) {
      const SurfaceIndex self(mesh);
      t = Clock::now();
      const PixelDistances d = pixel_distances(h, mesh, self);
      heat.push_back(since(t));
    }
  }
  std::printf("mesh: %zu vertices, %zu faces; picture %dx%d; median of %d rounds\n", mesh.vertex_count(),
              mesh.face_count(), width, height, rounds);
  std::printf("scene build %.3f s, rays %.3f s, shading %.3f s, png %.3f s: one picture %.3f s (scene included)\n",
              median(build), median(trace), median(paint), median(png),
              median(build) + median(trace) + median(paint) + median(png));
  std::printf("CPU time of one picture (all threads): %.3f s (scene %.3f s, rays %.3f s)\n", median(cpu),
              median(build_cpu), median(trace_cpu));
  std::printf("heat map distances (one view, once): %.3f s\n", heat[0]);
  return 0;
}
