#include <stdexcept>

#include "convert.hpp"
#include "gravifix/io.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::api {

Mesh read_ply(const std::string& path, ReadReport* report) {
  return detail::translate_errors([&] {
    PlyData data = gravifix::read_ply(path);
    if (report) {
      report->polygons_triangulated = data.stats.polygons_triangulated;
      report->faces_too_short = data.stats.faces_too_short;
      report->invalid_faces = data.stats.invalid_faces;
      report->nonfinite_vertices = data.stats.nonfinite_vertices;
    }
    return detail::to_public(std::move(data.mesh));
  });
}

void write_ply(const std::string& path, const Mesh& mesh, const std::vector<uint32_t>* orig_index) {
  detail::check_mesh(mesh, "write_ply: " + path);
  if (orig_index && orig_index->size() != mesh.vertex_count())
    throw std::invalid_argument("write_ply: " + path + ": orig_index holds " + std::to_string(orig_index->size()) +
                                " values for " + std::to_string(mesh.vertex_count()) + " vertices");
  detail::translate_errors([&] {
    // The writer takes an IndexedMesh: its arrays are copied here (the caller keeps its mesh).
    IndexedMesh im = detail::to_internal(Mesh(mesh));
    WriteOptions wo;
    std::vector<int32_t> orig;
    if (orig_index) {
      im.attributes = without_property(im.attributes, "orig_index");  // the given one replaces it
      orig.assign(orig_index->begin(), orig_index->end());
      wo.extra_vertex_ints.push_back({"orig_index", &orig});
    }
    gravifix::write_ply(path, im, wo);
  });
}

}  // namespace gravifix::api
