#include "mesh/clean_file.hpp"

#include <filesystem>

#include "mesh/clean_report.hpp"
#include "mesh/vertex_extent.hpp"
#include "mesh/vertex_normals.hpp"
#include "stream/atomic_write.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix {

namespace fs = std::filesystem;

namespace {

// The clean mesh's vertex attributes as written: normals recomputed when asked, and, when the
// input had attributes, where each vertex came from (provenance_layout).
void finish_attributes(IndexedMesh& m, const std::vector<uint32_t>& original_vertex, bool input_had_attributes,
                       bool recompute, std::vector<std::string>& comments) {
  if (recompute) {
    add_normal_attributes(m);
    recompute_normals(m);
    comments.push_back("nx ny nz: area-weighted normals of this mesh (--recompute-normals)");
  }
  if (!input_had_attributes) return;
  add_provenance(m.attributes, original_vertex);
  comments.push_back("vertex property 'input_index' = index of the input vertex, -1 and 'created' = 1 for a vertex "
                     "cleaning made");
}

}  // namespace

CleanFileResult clean_file(const std::string& input, const std::string& output, const CleanOptions& options,
                           const std::string& log_json, bool recompute_normals) {
  PlyData data = read_ply(input);
  const PlyElement* face_element = data.header.element("face");
  if (!face_element || face_element->count == 0)
    throw InputError(input + ": is a point cloud (no faces): there is no surface to clean");
  uint64_t at_nonfinite = 0;
  for (std::size_t f = 0; f < data.mesh.face_count(); ++f) at_nonfinite += !data.mesh.finite_face(f);
  if (at_nonfinite == data.mesh.face_count())
    throw no_usable_triangle_error(input, face_element->count, data.stats.faces_too_short,
                                   data.stats.invalid_faces, at_nonfinite);
  if (const VertexExtent e = measure_vertex_extent(data.mesh); e.misread())
    throw InputError(misread_message(input, e));
  CleanResult r;
  try {
    r = clean_mesh(data.mesh, options);
  } catch (const FaceSoupError& e) {
    throw InputError(input + ": " + e.what());  // the library does not know the file's name
  }
  // The reader already dropped faces with bad indices; they count as dropped invalid faces.
  r.log.invalid_faces_dropped += data.stats.invalid_faces;
  WriteOptions wo;
  wo.comments.push_back("gravifix clean of " + fs::path(input).filename().string());
  wo.comments.push_back("face property 'filled' = 1 marks faces made by filling holes that cleaning created");
  finish_attributes(r.mesh, r.original_vertex, !data.mesh.attributes.empty(), recompute_normals, wo.comments);
  wo.extra_elements = &data.extra_elements;
  write_ply(output, r.mesh, wo);
  CleanFileResult result{std::move(r.log), {}};
  result.log_text = clean_log_text(input, result.log);
  const fs::path out_path(output);
  write_text_atomic((out_path.parent_path() / (out_path.stem().string() + ".log")).string(), result.log_text);
  if (!log_json.empty()) write_text_atomic(log_json, clean_log_json(input, result.log));
  return result;
}

}  // namespace gravifix
