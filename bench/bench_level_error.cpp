// The error measure of `run` alone: measure_level_errors of level files against a clean file, as
// the run's `measure error` stage calls it, timed (wall, and the figures it gives, to compare builds).
// Usage: bench_level_error CLEAN.ply LEVEL.ply... [--threads N] [--no-ids]
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "pipeline/level_error.hpp"
#include "stream/ply_reader.hpp"

int main(int argc, char** argv) {
  std::string clean;
  std::vector<std::string> level_paths;
  int threads = 0;
  bool ids = true;  // pass each level's clean ids (--no-ids: search every sample)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--no-ids") ids = false;
    else if (clean.empty()) clean = a;
    else level_paths.push_back(a);
  }
  if (clean.empty() || level_paths.empty()) {
    std::fprintf(stderr, "usage: bench_level_error CLEAN.ply LEVEL.ply... [--threads N] [--no-ids]\n");
    return 1;
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  std::vector<gravifix::IndexedMesh> levels;
  std::vector<std::vector<uint32_t>> clean_ids;  // from each level's orig_index, as `run` knows them
  for (const std::string& p : level_paths) {
    levels.push_back(gravifix::read_ply(p).mesh);
    const gravifix::PropertyBlock& a = levels.back().attributes;
    const int k = a.find("orig_index");
    clean_ids.emplace_back();
    if (k < 0 || a.properties[std::size_t(k)].type != gravifix::PlyScalar::int32) continue;
    for (std::size_t v = 0; v < a.items(); ++v) {
      int32_t id;
      std::memcpy(&id, a.of(v) + a.properties[std::size_t(k)].offset, 4);
      clean_ids.back().push_back(static_cast<uint32_t>(id));
    }
  }
  std::vector<const gravifix::IndexedMesh*> ptrs;
  for (const auto& l : levels) ptrs.push_back(&l);
  const auto t0 = std::chrono::steady_clock::now();
  const auto errs = gravifix::measure_level_errors(clean, ptrs, std::filesystem::temp_directory_path().string(), 500000,
                                                   1000000, ids ? &clean_ids : nullptr);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t i = 0; i < errs.size(); ++i)
    std::printf("%s: max %.6g %% mean %.6g %% (%.17g / %.17g / %.17g), its searches %.3f s\n", level_paths[i].c_str(),
                errs[i].max_percent(), errs[i].mean_percent(), errs[i].max, errs[i].mean_clean_to_level,
                errs[i].mean_level_to_clean, errs[i].seconds);
  std::printf("measure_level_errors: %.3f s wall, %llu clean samples\n", s,
              static_cast<unsigned long long>(errs.empty() ? 0 : errs[0].clean_samples));
  return 0;
}
