// The public C++ simplify call on a PLY, timed: the reference for the Python module's overhead
// (bench/python_simplify.sh). usage: bench_api_simplify IN.ply TARGET ROUNDS
#include <gravifix/gravifix.hpp>

#include <chrono>
#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  if (argc != 4) return std::fprintf(stderr, "usage: bench_api_simplify IN.ply TARGET ROUNDS\n"), 1;
  namespace gfx = gravifix::api;
  const gfx::Mesh mesh = gfx::read_ply(argv[1]);
  const gfx::SimplifyOptions options{.targets = {std::stoull(argv[2])}, .measure_error = false};
  for (int r = 0; r < std::stoi(argv[3]); ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    // As a caller that keeps its mesh: the call copies it once, as the Python call copies the arrays.
    const std::vector<gfx::Level> levels = gfx::simplify(mesh, options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("c++ %.3f s %zu faces -> %zu faces\n", s, mesh.face_count(), levels.at(0).mesh.face_count());
  }
}
