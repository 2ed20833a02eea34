#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "args.hpp"
#include "commands.hpp"
#include "mesh/distance_heatmap.hpp"
#include "mesh/surface_distance.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::cli {

namespace {

void print_line(const char* what, const DistanceStats& s, double diag) {
  auto pct = [diag](double x) { return diag > 0 ? 100.0 * x / diag : 0.0; };
  std::printf("%-8s max %.6g (%.4f %%)  mean %.6g (%.4f %%)  rms %.6g (%.4f %%)  samples %llu\n", what, s.max,
              pct(s.max), s.mean, pct(s.mean), s.rms, pct(s.rms), static_cast<unsigned long long>(s.samples));
}

}  // namespace

int compare_command(const std::vector<std::string>& args) {
  std::string heatmap;
  const std::vector<std::string> files = Args("compare").text("--heatmap", heatmap).parse(args);
  if (files.size() > 2) throw std::invalid_argument("compare: give exactly two PLY files");
  if (files.size() < 2) throw std::invalid_argument("compare: give two PLY files, A (reference) and B");
  const std::string &a_path = files[0], &b_path = files[1];
  PlyData a = read_ply(a_path), b = read_ply(b_path);
  // The surface is the faces with three finite corners (surface_distance.hpp).
  for (const auto& [path, data] : {std::pair{&a_path, &a}, std::pair{&b_path, &b}}) {
    const IndexedMesh& m = data->mesh;
    if (m.face_count() == 0) throw InputError(*path + ": has no faces: there is no surface to compare");
    if (surface_face_count(m) == 0)
      throw InputError(*path + ": every one of its " + std::to_string(m.face_count()) +
                       " faces has a corner at a NaN/Inf vertex: there is no surface to compare");
  }
  const SurfaceComparison c = compare_surfaces(a.mesh, b.mesh);
  std::printf("A: %s (%zu faces), B: %s (%zu faces), A's bounding-box diagonal %.6g\n", a_path.c_str(),
              a.mesh.face_count(), b_path.c_str(), b.mesh.face_count(), c.diagonal_a);
  print_line("A->B", c.a_to_b, c.diagonal_a);
  print_line("B->A", c.b_to_a, c.diagonal_a);
  std::printf("hausdorff %.6g (%.4f %% of the diagonal)\n", c.hausdorff,
              c.diagonal_a > 0 ? 100.0 * c.hausdorff / c.diagonal_a : 0.0);
  if (!heatmap.empty()) {
    const IndexedMesh out = distance_heatmap(b.mesh, c);
    WriteOptions wo;
    wo.comments.push_back("gravifix compare heatmap: quality = distance to " + a_path +
                          ", colour ramp blue (0) to red (" + std::to_string(heatmap_top(c)) + ")");
    write_ply(heatmap, out, wo);
    std::printf("heatmap written to %s\n", heatmap.c_str());
  }
  return kOk;
}

}  // namespace gravifix::cli
