#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "args.hpp"
#include "commands.hpp"
#include "mesh/surface_distance.hpp"
#include "stream/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::cli {

namespace {

// Blue (0) -> cyan -> green -> yellow -> red (max): the usual error ramp.
void ramp(double t, uint8_t* rgba) {
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(2.0 * t - 0.5, 0.0, 1.0);
  const double g = t < 0.5 ? std::clamp(2.0 * t, 0.0, 1.0) : std::clamp(2.0 - 2.0 * t, 0.0, 1.0);
  const double b = std::clamp(1.0 - 2.0 * t, 0.0, 1.0);
  rgba[0] = static_cast<uint8_t>(std::lround(255 * r));
  rgba[1] = static_cast<uint8_t>(std::lround(255 * g));
  rgba[2] = static_cast<uint8_t>(std::lround(255 * b));
  rgba[3] = 255;
}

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
    IndexedMesh out = b.mesh;
    out.quality.assign(c.b_vertex_distance.begin(), c.b_vertex_distance.end());
    out.colors.resize(4 * out.vertex_count());
    const double top = c.b_to_a.max > 0 ? c.b_to_a.max : 1;
    for (std::size_t v = 0; v < out.vertex_count(); ++v) ramp(c.b_vertex_distance[v] / top, &out.colors[4 * v]);
    WriteOptions wo;
    wo.comments.push_back("gravifix compare heatmap: quality = distance to " + a_path +
                          ", colour ramp blue (0) to red (" + std::to_string(top) + ")");
    write_ply(heatmap, out, wo);
    std::printf("heatmap written to %s\n", heatmap.c_str());
  }
  return kOk;
}

}  // namespace gravifix::cli
