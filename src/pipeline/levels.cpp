#include "levels.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/surface_distance.hpp"
#include "simplify/seam_locks.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix {

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string level_name(uint64_t target) {
  if (target % 1000000 == 0) return std::to_string(target / 1000000) + "M";
  if (target % 1000 == 0) return std::to_string(target / 1000) + "K";
  return std::to_string(target);
}

std::string LevelOutcome::log_line() const {
  std::ostringstream s;
  s << "level " << name << ": " << vertices << " vertices, " << faces << " faces" << (reached ? "" : " (target not reached)")
    << "; max error " << max_error_percent << " % of the diagonal, mean " << mean_error_percent << " %; "
    << intersecting_pairs_found << " intersecting pairs and " << nonmanifold_found
    << " non-manifold elements before the check" << (repaired ? ", repaired by the clean loop" : "")
    << (clean ? "" : ", STILL NOT CLEAN") << "; rejections: link " << rejections.link << ", normal "
    << rejections.normal << ", needle " << rejections.needle << ", boundary " << rejections.boundary
    << ", boundary loop " << rejections.boundary_loop << ", locked " << rejections.locked << ", intersection "
    << rejections.intersection << "; check "
    << check_seconds << " s, compare " << compare_seconds << " s";
  if (!path.empty()) s << ", write " << write_seconds << " s; wrote " << path;
  return s.str();
}

void LevelOutcome::set_error(double max_percent, double mean_percent) {
  max_error_percent = max_percent;
  mean_error_percent = mean_percent;
  status = level_status_field(name, vertices, faces, max_error_percent, repaired);
}

namespace {

// The level's file, with `int orig_index` = index in the clean mesh.
void write_level(const SimplifyLevel& level, const std::string& path, const std::string& source_name,
                 const std::vector<uint32_t>* index_map) {
  std::vector<int32_t> orig(level.original_index.size());
  for (std::size_t v = 0; v < orig.size(); ++v) {
    const uint32_t i = level.original_index[v];
    orig[v] = static_cast<int32_t>(index_map ? (*index_map)[i] : i);
  }
  WriteOptions wo;
  wo.comments.push_back("gravifix level of " + source_name + " at " + std::to_string(level.target) +
                        " vertices; orig_index = vertex index in the clean mesh");
  wo.extra_vertex_ints.push_back({"orig_index", &orig});
  if (level.mesh.attributes.find("orig_index") >= 0) {  // a level simplified again: its own orig_index goes
    IndexedMesh m = level.mesh;
    m.attributes = without_property(m.attributes, "orig_index");
    write_ply(path, m, wo);
    return;
  }
  write_ply(path, level.mesh, wo);
}

}  // namespace

LevelOutcome finish_level(const SurfaceComparer* reference, SimplifyLevel& level, const std::string& path,
                          const std::string& source_name, const std::vector<uint32_t>* index_map) {
  LevelOutcome o;
  o.name = level_name(level.target);
  o.path = path;
  o.reached = level.reached;
  o.rejections = level.rejections;
  auto t0 = std::chrono::steady_clock::now();
  // A textured level's seam copies are checked as the one surface they make (seam_locks.hpp).
  const auto joined = seams_joined(level.mesh, seam_vertices(level.mesh));
  const IndexedMesh& check = joined ? *joined : level.mesh;
  const MeshDiagnosis d = diagnose_mesh(check);
  o.intersecting_pairs_found = level.intersecting_pairs >= 0 ? uint64_t(level.intersecting_pairs)
                                                             : find_self_intersections(check).pairs.size();
  o.nonmanifold_found = d.nonmanifold_edges + d.nonmanifold_vertices;
  if (o.nonmanifold_found || d.degenerate_faces || d.duplicate_faces || o.intersecting_pairs_found) {
    CleanOptions co;
    co.refine = false;
    CleanResult c = clean_mesh(level.mesh, co);
    o.repaired = true;
    o.clean = c.log.success;
    std::vector<uint32_t> idx(c.mesh.vertex_count());
    for (std::size_t v = 0; v < idx.size(); ++v) idx[v] = level.original_index[c.original_vertex[v]];
    level.original_index = std::move(idx);
    level.mesh = std::move(c.mesh);
  }
  o.check_seconds = since(t0);
  o.vertices = level.mesh.vertex_count();
  o.faces = level.mesh.face_count();

  t0 = std::chrono::steady_clock::now();
  if (!path.empty()) write_level(level, path, source_name, index_map);
  o.write_seconds = since(t0);

  if (reference) {
    t0 = std::chrono::steady_clock::now();
    const SurfaceComparison cmp = reference->compare(level.mesh);
    o.compare_seconds = since(t0);
    o.set_error(100 * cmp.hausdorff / cmp.diagonal_a,
                100 * std::max(cmp.a_to_b.mean, cmp.b_to_a.mean) / cmp.diagonal_a);
  }
  return o;
}

void remake_levels_below(std::vector<SimplifyLevel>& levels, std::size_t k, const SimplifyOptions& options) {
  if (k + 1 >= levels.size()) return;
  const SimplifyLevel& base = levels[k];
  SimplifyOptions so = options;
  so.targets.clear();
  for (std::size_t i = k + 1; i < levels.size(); ++i) so.targets.push_back(levels[i].target);
  so.locked = nullptr;
  so.watch = nullptr;  // per face of the first input, not of this level
  SimplifyResult r = simplify_mesh(base.mesh, so);
  std::size_t j = 0;
  for (std::size_t i = k + 1; i < levels.size(); ++i) {
    const uint64_t target = levels[i].target;
    SimplifyLevel next;
    if (j < r.levels.size() && r.levels[j].target == target) {
      next = std::move(r.levels[j++]);
      for (uint32_t& o : next.original_index) o = base.original_index[o];
      next.collapses += base.collapses;
      next.max_error = std::max(next.max_error, base.max_error);
    } else {
      next.mesh = base.mesh;
      next.original_index = base.original_index;
      next.vertices = base.mesh.vertex_count();
      next.faces = base.mesh.face_count();
      next.collapses = base.collapses;
      next.max_error = base.max_error;
      next.target = target;
      next.reached = false;
    }
    next.rejections = levels[i].rejections;
    next.seconds = levels[i].seconds;
    levels[i] = std::move(next);
  }
}

std::string LevelOutput::path(uint64_t target) const {
  if (stem.empty()) return "";
  return (std::filesystem::path(folder) / (stem + "_" + level_name(target) + ".ply")).string();
}

std::vector<LevelOutcome> make_levels(SimplifyResult& r, const SimplifyOptions& options, const LevelOutput& out,
                                      const SurfaceComparer* reference, const LevelHooks& hooks) {
  std::vector<LevelOutcome> outcomes;
  for (std::size_t i = 0; i < r.levels.size(); ++i) {
    if (hooks.before) hooks.before(i);
    SimplifyLevel& level = r.levels[i];
    outcomes.push_back(finish_level(reference, level, out.path(level.target), out.source_name, out.index_map));
    if (outcomes.back().repaired) remake_levels_below(r.levels, i, options);
    if (hooks.after) hooks.after(i, outcomes.back());
  }
  return outcomes;
}

}  // namespace gravifix
