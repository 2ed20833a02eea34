// Writes a copy of a PLY scan with the vertex properties a scanner adds: area-weighted normals
// (float nx ny nz) and two float scalar fields (confidence, intensity), for the attribute cost of
// `run` (bench/attributes_run.sh). Usage: add_vertex_fields IN.ply OUT.ply
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include "mesh/vertex_normals.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: add_vertex_fields IN.ply OUT.ply\n");
    return 1;
  }
  try {
    gravifix::PlyData d = gravifix::read_ply(argv[1]);
    gravifix::IndexedMesh& m = d.mesh;
    gravifix::add_normal_attributes(m);
    gravifix::recompute_normals(m);
    gravifix::PropertyBlock b = m.attributes.layout();
    b.add("confidence", gravifix::PlyScalar::float32);
    b.add("intensity", gravifix::PlyScalar::float32);
    b.bytes.resize(m.vertex_count() * b.stride);
    const int conf = b.find("confidence"), inten = b.find("intensity");
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
      std::copy_n(m.attributes.of(v), m.attributes.stride, b.of(v));
      // Smooth fields of the position, as a scanner's confidence and return intensity are.
      const double* p = &m.positions[3 * v];
      gravifix::set_value(b, b.of(v), conf, 0.5 + 0.5 * std::sin(p[0] * 3.1) * std::cos(p[1] * 1.7));
      gravifix::set_value(b, b.of(v), inten, 200 + 50 * std::sin(p[2] * 0.9));
    }
    m.attributes = std::move(b);
    gravifix::WriteOptions wo;
    wo.extra_elements = &d.extra_elements;
    gravifix::write_ply(argv[2], m, wo);
    std::printf("%s: %zu vertices, %zu faces, +%u bytes per vertex\n", argv[2], m.vertex_count(), m.face_count(),
                m.attributes.stride);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "add_vertex_fields: %s\n", e.what());
    return 2;
  }
  return 0;
}
