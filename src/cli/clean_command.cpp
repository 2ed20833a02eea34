#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "commands.hpp"
#include "mesh/clean.hpp"
#include "mesh/clean_report.hpp"
#include "mesh/status_string.hpp"
#include "mesh/vertex_normals.hpp"
#include "mesh/vertex_extent.hpp"
#include "stream/atomic_write.hpp"
#include "stream/errors.hpp"
#include "stream/heap_policy.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::cli {

namespace fs = std::filesystem;

namespace {

std::string default_output(const std::string& input, const std::string& suffix) {
  fs::path p(input);
  return (p.parent_path() / (p.stem().string() + suffix + ".ply")).string();
}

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

int clean_command(const std::vector<std::string>& args) {
  std::string input, output, log_json;
  CleanOptions opt;
  bool quiet = false, recompute = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw std::invalid_argument("clean: " + a + " needs a value");
      return args[++i];
    };
    if (a == "-o" || a == "--output") output = value();
    else if (a == "--log-json") log_json = value();
    else if (a == "--max-iterations") opt.max_iterations = static_cast<uint32_t>(parse_count(value(), "clean: --max-iterations", 0, 1000));
    else if (a == "--quiet") quiet = true;
    else if (a == "--recompute-normals") recompute = true;
    else if (a.starts_with("-")) throw std::invalid_argument("clean: unknown option " + a);
    else if (input.empty()) input = a;
    else throw std::invalid_argument("clean: one input file at a time (use batch for folders)");
  }
  if (input.empty()) throw std::invalid_argument("clean: give the PLY file to clean");
  if (output.empty()) output = default_output(input, "_clean");

  keep_freed_heap_memory();  // in core: reuse freed arrays (stream/heap_policy.hpp)
  PlyData data = read_ply(input);
  const PlyElement* face_element = data.header.element("face");
  if (!face_element || face_element->count == 0)
    throw InputError(input + ": is a point cloud (no faces): there is no surface to clean");
  uint64_t at_nonfinite = 0;
  for (std::size_t f = 0; f < data.mesh.face_count(); ++f) at_nonfinite += !data.mesh.finite_face(f);
  if (at_nonfinite == data.mesh.face_count())
    throw no_usable_triangle_error(input, face_element->count, data.stats.faces_too_short, data.stats.invalid_faces,
                                   at_nonfinite);
  if (const VertexExtent e = measure_vertex_extent(data.mesh); e.misread()) throw InputError(misread_message(input, e));
  CleanResult r = clean_mesh(data.mesh, opt);
  if (data.stats.invalid_faces) {
    // The reader already dropped faces with bad indices; they count as dropped invalid faces.
    r.log.invalid_faces_dropped += data.stats.invalid_faces;
  }
  WriteOptions wo;
  wo.comments.push_back("gravifix clean of " + fs::path(input).filename().string());
  wo.comments.push_back("face property 'filled' = 1 marks faces made by filling holes that cleaning created");
  finish_attributes(r.mesh, r.original_vertex, !data.mesh.attributes.empty(), recompute, wo.comments);
  wo.extra_elements = &data.extra_elements;
  write_ply(output, r.mesh, wo);
  const std::string text = clean_log_text(input, r.log);
  const fs::path out_path(output);
  write_text_atomic((out_path.parent_path() / (out_path.stem().string() + ".log")).string(), text);
  if (!log_json.empty()) write_text_atomic(log_json, clean_log_json(input, r.log));
  if (!quiet) std::cout << text;
  else std::cout << clean_status(r.log).str() << "\n";
  if (!r.log.success) {
    std::cerr << "gravifix: warning: " << input << ": the result did not pass every check; wrote the best result to "
              << output << " (see the log for what remains)\n";
    return kNotClean;
  }
  return kOk;
}

}  // namespace gravifix::cli
