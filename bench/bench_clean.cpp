// Whole `clean` on a scan-like mesh with every defect kind of the injector: per-routine timings,
// throughput and peak RSS. Usage: bench_clean [--faces N] [--defects-per-kind K]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "sample/defect_injector.hpp"
#include "mesh/clean.hpp"
#include "sample/scan_sample.hpp"
#include "core/memory.hpp"
#include "mesh/status_string.hpp"

int main(int argc, char** argv) {
  uint64_t faces = 4'000'000;
  uint32_t per_kind = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    if (a == "--faces") faces = std::stoull(argv[i + 1]);
    else if (a == "--defects-per-kind") per_kind = static_cast<uint32_t>(std::stoul(argv[i + 1]));
  }
  gravifix::keep_freed_heap_memory();  // as `gravifix clean` does
  auto opt = gravifix::scan_sample_options_for_faces(faces);
  opt.defects = false;
  gravifix::IndexedMesh m = gravifix::make_scan_sample(opt);
  auto report = gravifix::inject::inject_defects(m, gravifix::inject::InjectionOptions::all(per_kind, 3));
  gravifix::inject::drop_out_of_range_faces(m);  // what the PLY reader does before clean sees a file
  std::printf("input: %zu faces, %zu vertices, %zu defects injected\n", m.face_count(), m.vertex_count(),
              report.defects.size());
  const auto t0 = std::chrono::steady_clock::now();
  gravifix::CleanResult r = gravifix::clean_mesh(m);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  for (const auto& t : r.log.timings) std::printf("  %-24s %8.3f s\n", t.step.c_str(), t.seconds);
  for (const auto& it : r.log.iterations)
    std::printf("  iteration %u: %llu intersecting pairs, %llu faces removed, %llu holes filled, %.3f s\n", it.index,
                static_cast<unsigned long long>(it.intersecting_pairs),
                static_cast<unsigned long long>(it.faces_removed), static_cast<unsigned long long>(it.holes_filled),
                it.seconds);
  std::printf("clean: %.3f s, %.0f triangles/s, peak RSS %.0f MiB, result %s\n", s, m.face_count() / s,
              ru.ru_maxrss / 1024.0, r.log.success ? "clean" : "partial");
  std::printf("status: %s\n", gravifix::clean_status(r.log).str().c_str());
  return 0;
}
