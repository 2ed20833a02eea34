#include <chrono>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "args.hpp"
#include "commands.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/status_string.hpp"
#include "pipeline/levels.hpp"
#include "simplify/guarded_simplify.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/atomic_write.hpp"
#include "core/errors.hpp"
#include "core/memory.hpp"
#include "stream/ply_reader.hpp"

namespace gravifix::cli {

namespace fs = std::filesystem;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int simplify_command(const std::vector<std::string>& args) {
  std::string out_dir;
  std::vector<uint64_t> targets = {1000000, 100000, 50000};
  uint64_t min_vertices = 50000;
  bool recompute_normals = false;
  const std::string input = Args("simplify")
                                .targets("--targets", targets)
                                .text("--out", out_dir)
                                .count("--min-vertices", min_vertices)
                                .flag("--recompute-normals", recompute_normals)
                                .parse_one(args, "simplify: one input file at a time");
  if (input.empty()) throw std::invalid_argument("simplify: give the (clean) PLY file to simplify");
  const fs::path in_path(input);
  if (out_dir.empty()) out_dir = in_path.parent_path().string();
  if (!out_dir.empty() && !fs::is_directory(out_dir) && !fs::is_regular_file(in_path))
    throw IoError(input + ": no such file");  // before making a folder for it
  make_output_folder(out_dir);
  std::string stem = in_path.stem().string();
  if (stem.size() > 6 && stem.ends_with("_clean")) stem.resize(stem.size() - 6);

  keep_freed_heap_memory();  // in core: reuse freed arrays (stream/heap_policy.hpp)
  const auto t_start = std::chrono::steady_clock::now();
  PlyData data = read_ply(input);
  const double read_seconds = since(t_start);
  const IndexedMesh& mesh = data.mesh;
  if (mesh.face_count() == 0) throw InputError(input + ": has no faces: nothing to simplify");
  if (mesh.vertex_count() < min_vertices) {
    std::cout << input << ": " << mesh.vertex_count() << " vertices, under " << min_vertices
              << ": not simplified (--min-vertices)\n";
    return kOk;
  }
  // The simplifier expects a clean manifold (the output of `clean`). On anything else it still
  // runs and each level is repaired, but the levels then measure against the defects too.
  auto t0 = std::chrono::steady_clock::now();
  const MeshDiagnosis in = diagnose_mesh(mesh);
  const double diagnose_seconds = since(t0);
  const uint64_t defects = in.nonmanifold_edges + in.nonmanifold_vertices + in.inconsistent_edges + in.degenerate_faces +
                           in.duplicate_faces;
  std::ostringstream log;
  if (defects)
    log << "warning: " << input << " is not a clean manifold (" << in.nonmanifold_edges << " non-manifold edges, "
        << in.nonmanifold_vertices << " non-manifold vertices, " << in.inconsistent_edges << " orientation flips, "
        << in.degenerate_faces << " degenerate and " << in.duplicate_faces
        << " duplicate faces): each level is repaired, but `gravifix clean` first (or `gravifix run`) gives the "
           "intended levels\n";
  SimplifyOptions so;
  so.targets = targets;
  so.recompute_normals = recompute_normals;
  std::ostringstream guard_log;
  SimplifyResult r = simplify_guarded(mesh, so, &guard_log);
  log << "gravifix simplify " << input << ": " << mesh.vertex_count() << " vertices, " << mesh.face_count()
      << " faces; " << r.collapses << " collapses in " << r.seconds << " s (" << r.passes << " passes, "
      << r.parallel_passes << " of them on all cores, " << r.serial_leftovers << " candidates left to serial sweeps)\n"
      << guard_log.str() << "read " << read_seconds << " s, input checked in " << diagnose_seconds << " s\n";
  bool all_ok = true;
  std::string fields;
  const SurfaceComparer reference(mesh);  // the clean mesh's index, built once for every level
  log << "error measure: the input's distance index and " << reference.samples() << " samples ("
      << (reference.centroids_sampled() ? "vertices and face centroids" : "vertices") << ") in "
      << reference.seconds().index << " s\n";
  const LevelOutput files{out_dir, stem, in_path.filename().string()};
  for (const LevelOutcome& o : make_levels(r, so, files, &reference)) {
    log << o.log_line() << "\n";
    if (!o.clean) all_ok = false;
    fields += (fields.empty() ? "" : ";") + o.status.key + "=" + o.status.value;
  }
  if (!fields.empty()) log << "status fields: " << fields << "\n";
  if (r.levels.empty()) log << "no target is below the input's vertex count: nothing written\n";
  log << "whole process (read, check, simplify, levels checked, measured and written): " << since(t_start) << " s\n";
  std::cout << log.str();
  write_text_atomic((fs::path(out_dir) / (stem + "_simplify.log")).string(), log.str());
  return all_ok ? kOk : kNotClean;
}

}  // namespace gravifix::cli
