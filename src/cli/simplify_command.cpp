#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/status_string.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/atomic_write.hpp"
#include "stream/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::cli {

namespace fs = std::filesystem;

namespace {

// 1000000 -> "1M", 100000 -> "100K", 12345 -> "12345".
std::string level_name(uint64_t target) {
  if (target % 1000000 == 0) return std::to_string(target / 1000000) + "M";
  if (target % 1000 == 0) return std::to_string(target / 1000) + "K";
  return std::to_string(target);
}

std::vector<uint64_t> parse_targets(const std::string& s) {
  std::vector<uint64_t> t;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    uint64_t v = 0;
    try {
      v = std::stoull(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || v == 0) throw std::invalid_argument("simplify: bad target \"" + item + "\" in --targets");
    t.push_back(v);
  }
  return t;
}

}  // namespace

int simplify_command(const std::vector<std::string>& args) {
  std::string input, out_dir;
  std::vector<uint64_t> targets = {1000000, 100000, 50000};
  uint64_t min_vertices = 50000;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw std::invalid_argument("simplify: " + a + " needs a value");
      return args[++i];
    };
    if (a == "--targets") targets = parse_targets(value());
    else if (a == "--out") out_dir = value();
    else if (a == "--min-vertices") min_vertices = std::stoull(value());
    else if (a.starts_with("-")) throw std::invalid_argument("simplify: unknown option " + a);
    else if (input.empty()) input = a;
    else throw std::invalid_argument("simplify: one input file at a time");
  }
  if (input.empty()) throw std::invalid_argument("simplify: give the (clean) PLY file to simplify");
  const fs::path in_path(input);
  if (out_dir.empty()) out_dir = in_path.parent_path().string();
  if (!out_dir.empty() && !fs::is_directory(out_dir)) throw IoError(out_dir + ": output folder does not exist");
  std::string stem = in_path.stem().string();
  if (stem.size() > 6 && stem.ends_with("_clean")) stem.resize(stem.size() - 6);

  PlyData data = read_ply(input);
  const IndexedMesh& mesh = data.mesh;
  if (mesh.face_count() == 0) throw InputError(input + ": has no faces: nothing to simplify");
  if (mesh.vertex_count() < min_vertices) {
    std::cout << input << ": " << mesh.vertex_count() << " vertices, under " << min_vertices
              << ": not simplified (--min-vertices)\n";
    return kOk;
  }
  SimplifyOptions so;
  so.targets = targets;
  SimplifyResult r = simplify_mesh(mesh, so);
  std::ostringstream log;
  log << "gravifix simplify " << input << ": " << mesh.vertex_count() << " vertices, " << mesh.face_count()
      << " faces; " << r.collapses << " collapses in " << r.seconds << " s\n";
  bool all_ok = true;
  std::string fields;
  for (SimplifyLevel& level : r.levels) {
    // Check each level with the clean checks; repair what the collapses broke (rare), keeping
    // original vertices (no refinement, so no new vertex enters a level).
    const MeshDiagnosis d = diagnose_mesh(level.mesh);
    const uint64_t si = find_self_intersections(level.mesh).pairs.size();
    uint64_t repaired = 0;
    if (d.nonmanifold_edges || d.nonmanifold_vertices || d.degenerate_faces || d.duplicate_faces || si) {
      CleanOptions co;
      co.refine = false;
      CleanResult c = clean_mesh(level.mesh, co);
      repaired = 1;
      std::vector<uint32_t> idx(c.mesh.vertex_count());
      for (std::size_t v = 0; v < idx.size(); ++v) idx[v] = level.original_index[c.original_vertex[v]];
      level.original_index = std::move(idx);
      level.mesh = std::move(c.mesh);
      if (!c.log.success) all_ok = false;
    }
    std::vector<int32_t> orig(level.original_index.begin(), level.original_index.end());
    WriteOptions wo;
    wo.comments.push_back("gravifix simplify of " + in_path.filename().string() + " to " +
                          std::to_string(level.target) + " vertices; orig_index = vertex index in the input");
    wo.extra_vertex_ints.push_back({"orig_index", &orig});
    const std::string out = (fs::path(out_dir) / (stem + "_" + level_name(level.target) + ".ply")).string();
    write_ply(out, level.mesh, wo);
    const SurfaceComparison cmp = compare_surfaces(mesh, level.mesh);
    log << "level " << level_name(level.target) << ": " << level.mesh.vertex_count() << " vertices, "
        << level.mesh.face_count() << " faces" << (level.reached ? "" : " (target not reached)") << "; max error "
        << 100 * cmp.hausdorff / cmp.diagonal_a << " % of the diagonal, mean "
        << 100 * std::max(cmp.a_to_b.mean, cmp.b_to_a.mean) / cmp.diagonal_a << " %; " << si
        << " intersecting pairs and " << d.nonmanifold_edges + d.nonmanifold_vertices
        << " non-manifold elements before the check" << (repaired ? ", repaired by the clean loop" : "")
        << "; rejections: link " << level.rejections.link << ", normal " << level.rejections.normal << ", needle "
        << level.rejections.needle << ", boundary " << level.rejections.boundary << ", boundary loop "
        << level.rejections.boundary_loop << ", locked " << level.rejections.locked << "; wrote " << out << "\n";
    const StatusField f = level_status_field(level_name(level.target), level.mesh.vertex_count(),
                                             level.mesh.face_count(), 100 * cmp.hausdorff / cmp.diagonal_a, repaired);
    fields += (fields.empty() ? "" : ";") + f.key + "=" + f.value;
  }
  if (!fields.empty()) log << "status fields: " << fields << "\n";
  if (r.levels.empty()) log << "no target is below the input's vertex count: nothing written\n";
  std::cout << log.str();
  write_text_atomic((fs::path(out_dir) / (stem + "_simplify.log")).string(), log.str());
  return all_ok ? kOk : kNotClean;
}

}  // namespace gravifix::cli
