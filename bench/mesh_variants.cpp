// Inputs the project did not generate in its own order, for the benchmarks (never committed):
//   mesh_variants shuffle IN.ply OUT.ply [--seed S]
//       the same mesh with its vertex order and face order permuted at random and each face's
//       corners rotated (orientation kept), as another tool might export it;
//   mesh_variants refine IN.ply OUT.ply [--levels K] [--noise F] [--seed S]
//       K midpoint subdivisions (each triangle into four), every new vertex moved along the mean
//       of its edge's two vertex normals by uniform noise of up to F (default 0.05) times the edge
//       length; new vertices are numbered after the old ones, as subdivision tools write them.
// Colours are kept (a new vertex gets its edge's first endpoint's colour); output is binary PLY.
#include <cstdio>
#include <string>

#include "sample/mesh_variants.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: mesh_variants shuffle IN.ply OUT.ply [--seed S]\n"
               "       mesh_variants refine IN.ply OUT.ply [--levels K] [--noise F] [--seed S]\n");
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) return usage();
  const std::string mode = argv[1], in_path = argv[2], out_path = argv[3];
  uint64_t seed = 1;
  int levels = 3;
  double noise = 0.05;
  for (int i = 4; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seed") seed = std::stoull(argv[i + 1]);
    else if (a == "--levels") levels = std::stoi(argv[i + 1]);
    else if (a == "--noise") noise = std::stod(argv[i + 1]);
    else return usage();
  }
  gravifix::IndexedMesh m = gravifix::read_ply(in_path).mesh;
  if (mode == "shuffle") {
    m = gravifix::shuffled_copy(m, seed);
  } else if (mode == "refine") {
    m = gravifix::noisy_refinement(m, levels, noise, seed);
  } else {
    return usage();
  }
  gravifix::write_ply(out_path, m);
  std::printf("%s: %zu vertices, %zu faces\n", out_path.c_str(), m.vertex_count(), m.face_count());
  return 0;
}
