#include "run_pipeline.hpp"

#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <sstream>

#include "levels.hpp"
#include "mesh/clean_report.hpp"
#include "mesh/status_string.hpp"
#include "simplify/qem_simplify.hpp"
#include "stream/atomic_write.hpp"
#include "stream/errors.hpp"
#include "stream/json_text.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix {

namespace fs = std::filesystem;

uint64_t peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return uint64_t(u.ru_maxrss) * 1024;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string stem_of(const std::string& input) {
  std::string s = fs::path(input).stem().string();
  return s;
}

}  // namespace

RunResult run_pipeline(const std::string& input, const RunOptions& opt) {
  const auto t_start = Clock::now();
  RunResult r;
  if (!opt.out_dir.empty() && !fs::is_directory(opt.out_dir))
    throw IoError(opt.out_dir + ": output folder does not exist");
  const fs::path out_dir = opt.out_dir.empty() ? fs::path(input).parent_path() : fs::path(opt.out_dir);
  const std::string stem = stem_of(input);
  auto report = [&](const std::string& stage, uint64_t done, uint64_t total) {
    if (!opt.progress) return;
    RunProgress p;
    p.stage = stage;
    p.done = done;
    p.total = total;
    p.elapsed_seconds = since(t_start);
    opt.progress(p);
  };
  std::ostringstream log;
  auto json = [&](const std::string& routine, double seconds, const std::string& details) {
    std::ostringstream j;
    j << "{\"routine\": " << json_string(routine) << ", \"seconds\": " << json_number(seconds)
      << ", \"peak_rss_bytes\": " << peak_rss_bytes();
    if (!details.empty()) j << ", " << details;
    j << "}";
    r.log_json_lines.push_back(j.str());
  };

  report("read", 0, 1);
  auto t0 = Clock::now();
  PlyData data = read_ply(input);
  if (data.mesh.face_count() == 0)
    throw InputError(input + ": is a point cloud (no faces): there is no surface to clean");
  json("read", since(t0), "\"vertices\": " + std::to_string(data.mesh.vertex_count()) +
                              ", \"faces\": " + std::to_string(data.mesh.face_count()));
  log << "gravifix run " << input << "\n";
  r.clusters = 1;

  report("clean", 0, 1);
  t0 = Clock::now();
  CleanOptions co;
  co.max_iterations = opt.max_iterations;
  CleanResult c = clean_mesh(data.mesh, co);
  c.log.invalid_faces_dropped += data.stats.invalid_faces;
  data.mesh = IndexedMesh();
  json("clean", since(t0), "\"log\": " + clean_log_json(input, c.log));
  log << clean_log_text(input, c.log);
  r.clean_ok = c.log.success;

  report("write clean", 0, 1);
  t0 = Clock::now();
  r.clean_path = (out_dir / (stem + "_clean.ply")).string();
  WriteOptions wo;
  wo.comments.push_back("gravifix run: clean mesh of " + fs::path(input).filename().string());
  wo.comments.push_back("face property 'filled' = 1 marks faces made by filling holes that cleaning created");
  write_ply(r.clean_path, c.mesh, wo);
  json("write clean", since(t0), "\"path\": " + json_string(r.clean_path));

  StatusString status = clean_status(c.log);
  const IndexedMesh& clean = c.mesh;
  if (clean.vertex_count() < opt.min_vertices) {
    log << "clean mesh has " << clean.vertex_count() << " vertices, under " << opt.min_vertices
        << ": no levels made\n";
  } else {
    report("simplify", 0, 1);
    t0 = Clock::now();
    SimplifyOptions so;
    so.targets = opt.targets;
    SimplifyResult s = simplify_mesh(clean, so);
    json("simplify", since(t0), "\"collapses\": " + std::to_string(s.collapses) +
                                    ", \"levels\": " + std::to_string(s.levels.size()));
    log << "simplify: " << s.collapses << " collapses in " << s.seconds << " s\n";
    for (std::size_t i = 0; i < s.levels.size(); ++i) {
      SimplifyLevel& level = s.levels[i];
      report("level " + level_name(level.target), i, s.levels.size());
      t0 = Clock::now();
      const std::string path = (out_dir / (stem + "_" + level_name(level.target) + ".ply")).string();
      const LevelOutcome o = finish_level(clean, level, path, fs::path(input).filename().string());
      json("level " + o.name, since(t0),
           "\"vertices\": " + std::to_string(o.vertices) + ", \"faces\": " + std::to_string(o.faces) +
               ", \"max_error_percent\": " + json_number(o.max_error_percent) +
               ", \"mean_error_percent\": " + json_number(o.mean_error_percent) +
               ", \"repaired\": " + (o.repaired ? "true" : "false") + ", \"clean\": " + (o.clean ? "true" : "false"));
      log << o.log_line() << "\n";
      if (!o.clean) r.levels_ok = false;
      r.level_paths.push_back(path);
      status.fields.push_back(o.status);
    }
  }
  r.status = status.str();
  r.seconds = since(t_start);
  json("run", r.seconds, "\"clusters\": " + std::to_string(r.clusters) + ", \"status\": " + json_string(r.status));
  log << "status: " << r.status << "\n"
      << "run: " << r.seconds << " s, peak RSS " << peak_rss_bytes() / (1 << 20) << " MiB, " << r.clusters
      << " cluster(s)\n";
  r.log_text = log.str();
  std::string jl;
  for (const auto& l : r.log_json_lines) jl += l + "\n";
  write_text_atomic((out_dir / (stem + ".log")).string(), r.log_text);
  write_text_atomic((out_dir / (stem + ".log.jsonl")).string(), jl);
  write_text_atomic((out_dir / (stem + ".status")).string(), r.status + "\n");
  report("done", 1, 1);
  return r;
}

}  // namespace gravifix
