// The in-core reference of the scale benchmark: what a user does today without gravifix —
// OpenMesh reads the whole PLY (OpenMesh::IO::read_mesh, vertex colours on) and its Decimater
// (quadrics + normal-flip check, the MeshLab-like setup) simplifies to the target, then writes it.
// No cleaning. Prints one line: input, time per step, peak RSS (getrusage).
// Usage: ref_openmesh IN.ply OUT.ply TARGET_VERTICES
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "openmesh_decimate.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double peak_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: ref_openmesh IN.ply OUT.ply TARGET_VERTICES\n");
    return 1;
  }
  const std::string in = argv[1], out = argv[2];
  const std::size_t target = std::stoull(argv[3]);
  OMesh m;
  m.request_vertex_colors();
  OpenMesh::IO::Options ropt = OpenMesh::IO::Options::VertexColor;
  auto t0 = Clock::now();
  if (!OpenMesh::IO::read_mesh(m, in, ropt)) {
    std::fprintf(stderr, "ref_openmesh: cannot read %s\n", in.c_str());
    return 2;
  }
  const double t_read = since(t0);
  const std::size_t nf = m.n_faces();
  t0 = Clock::now();
  openmesh_decimate(m, target);
  const double t_dec = since(t0);
  t0 = Clock::now();
  OpenMesh::IO::Options wopt = OpenMesh::IO::Options::Binary | OpenMesh::IO::Options::VertexColor;
  if (!OpenMesh::IO::write_mesh(m, out, wopt)) {
    std::fprintf(stderr, "ref_openmesh: cannot write %s\n", out.c_str());
    return 2;
  }
  const double t_write = since(t0);
  std::printf("ref_openmesh %s: %zu faces -> %zu vertices; read %.1f s, decimate %.1f s, write %.1f s, total %.1f s; "
              "peak RSS %.0f MiB\n",
              in.c_str(), nf, m.n_vertices(), t_read, t_dec, t_write, t_read + t_dec + t_write, peak_mib());
  return 0;
}
