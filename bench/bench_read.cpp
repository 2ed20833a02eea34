// Read throughput of gravifix's PLY reader against OpenMesh's reader (OpenMesh::IO::read_mesh) on
// the same files in the same run, from the page cache. Reports MB/s, medians of several runs, and
// the ratio. Usage: bench_read [--faces N] [--ascii-faces N] [--runs R] [--dir DIR]
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sample/scan_sample.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Pulls the file into the page cache so every reader is measured on the same warm data.
void warm(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<char> buf(1 << 20);
  while (f.read(buf.data(), buf.size()) || f.gcount() > 0) {
  }
}

template <class F>
double time_runs(int runs, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    auto t0 = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return median(t);
}

struct Row {
  std::string what;
  double mb;
  double gravifix_s;
  double openmesh_s;
};

Row measure(const std::string& label, const std::string& path, int runs) {
  warm(path);
  const double mb = std::filesystem::file_size(path) / 1e6;
  std::size_t faces = 0;
  double g = time_runs(runs, [&] { faces = gravifix::read_ply(path).mesh.face_count(); });
  std::size_t om_faces = 0;
  double o = time_runs(runs, [&] {
    OpenMesh::TriMesh_ArrayKernelT<> m;
    m.request_vertex_colors();
    OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexColor;
    if (!OpenMesh::IO::read_mesh(m, path, opt)) std::fprintf(stderr, "OpenMesh failed to read %s\n", path.c_str());
    om_faces = m.n_faces();
  });
  if (faces != om_faces)
    std::fprintf(stderr, "note: %s: gravifix read %zu faces, OpenMesh %zu\n", label.c_str(), faces, om_faces);
  return {label, mb, g, o};
}

}  // namespace

int main(int argc, char** argv) {
  uint64_t faces = 4'200'000, ascii_faces = 1'000'000;
  int runs = 5;
  std::string dir = std::filesystem::temp_directory_path().string();
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    if (a == "--faces") faces = std::stoull(argv[i + 1]);
    else if (a == "--ascii-faces") ascii_faces = std::stoull(argv[i + 1]);
    else if (a == "--runs") runs = std::stoi(argv[i + 1]);
    else if (a == "--dir") dir = argv[i + 1];
  }
  const std::string bin = dir + "/gravifix-bench-read.ply";
  const std::string asc = dir + "/gravifix-bench-read-ascii.ply";
  {
    auto o = gravifix::scan_sample_options_for_faces(faces);
    gravifix::write_ply(bin, gravifix::make_scan_sample(o));
    auto oa = gravifix::scan_sample_options_for_faces(ascii_faces);
    gravifix::write_ply_ascii(asc, gravifix::make_scan_sample(oa));
  }
  std::vector<Row> rows = {measure("binary_little_endian", bin, runs), measure("ascii", asc, runs)};
  std::printf("%-22s %9s %12s %12s %14s %14s %8s\n", "file", "MB", "gravifix_s", "openmesh_s", "gravifix_MB/s",
              "openmesh_MB/s", "ratio");
  for (const auto& r : rows)
    std::printf("%-22s %9.1f %12.3f %12.3f %14.0f %14.0f %7.1fx\n", r.what.c_str(), r.mb, r.gravifix_s,
                r.openmesh_s, r.mb / r.gravifix_s, r.mb / r.openmesh_s, r.openmesh_s / r.gravifix_s);
  std::printf("(medians of %d runs, files in the page cache; binary %llu faces, ascii %llu faces)\n", runs,
              static_cast<unsigned long long>(faces), static_cast<unsigned long long>(ascii_faces));
  std::filesystem::remove(bin);
  std::filesystem::remove(asc);
  return 0;
}
