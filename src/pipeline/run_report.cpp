#include "run_report.hpp"
#include "core/memory.hpp"

#include <algorithm>

#include "band_stage.hpp"
#include "levels.hpp"
#include "mesh/clean_report.hpp"
#include "partition.hpp"
#include "piecewise_simplify.hpp"
#include "stitch_stage.hpp"
#include "stream/atomic_write.hpp"
#include "stream/json_text.hpp"
#include "test_pause.hpp"

namespace gravifix {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

JsonFields& JsonFields::add(const char* key, double value) { return raw(key, json_number(value)); }
JsonFields& JsonFields::add(const char* key, const std::string& value) { return raw(key, json_string(value)); }

JsonFields& JsonFields::raw(const char* key, const std::string& json) {
  if (!text_.empty()) text_ += ", ";
  text_ += json_string(key) + ": " + json;
  return *this;
}

RunReporter::RunReporter(const RunOptions& options) : options_(options), start_(std::chrono::steady_clock::now()) {}

double RunReporter::elapsed() const { return since(start_); }

void RunReporter::progress(const std::string& stage, uint64_t done, uint64_t total) {
  if (done == 0) pause_if_asked(stage);
  if (!options_.progress) return;
  RunProgress p;
  p.stage = stage;
  p.done = done;
  p.total = total;
  p.elapsed_seconds = elapsed();
  if (predicted_total_ > 0 && stage != "clusters") eta_ = std::max(0.0, predicted_total_ - p.elapsed_seconds);
  p.eta_seconds = eta_;
  options_.progress(p);
}

void RunReporter::predict_total(double seconds) {
  predicted_total_ = seconds;
  eta_ = std::max(0.0, predicted_total_ - elapsed());
}

void RunReporter::routine(const std::string& name, double seconds, const JsonFields& details, uint64_t stage_peak) {
  std::ostringstream j;
  j << "{\"routine\": " << json_string(name) << ", \"seconds\": " << json_number(seconds)
    << ", \"peak_rss_bytes\": " << peak_rss_bytes();
  if (stage_peak) j << ", \"stage_peak_rss_bytes\": " << stage_peak;
  if (!details.str().empty()) j << ", " << details.str();
  j << "}";
  json_.push_back(j.str());
}

void RunReporter::between_stages_line() {
  JsonFields j;
  double total = 0;
  for (const StepTiming& t : between_) {
    j.add(("after " + t.step).c_str(), t.seconds);
    total += t.seconds;
  }
  routine("between stages", total, j);
}

std::string byte_text(uint64_t b) {
  std::ostringstream s;
  s.precision(3);
  if (b >= (uint64_t(1) << 30)) s << double(b) / double(uint64_t(1) << 30) << " GiB";
  else s << double(b) / double(uint64_t(1) << 20) << " MiB";
  return s.str();
}

JsonFields to_json(const PartitionStats& ps, uint32_t clusters) {
  JsonFields j;
  j.add("clusters", clusters).add("triangles", ps.triangles).add("ghost_records", ps.ghost_records);
  j.add("vertices_welded", ps.vertices_welded).add("shells", ps.shells).add("components_joined", ps.components_joined);
  j.add("vertices_snapped", ps.vertices_snapped).add("join_tolerance", ps.join_tolerance);
  j.add("join_candidate_faces", ps.join_candidate_faces).add("join_skipped_components", ps.join_skipped_components);
  j.add("seconds_vertices", ps.seconds_vertices).add("seconds_weld", ps.seconds_weld).add("seconds_faces", ps.seconds_faces);
  return j;
}

JsonFields to_json(const ClusterSummary& s) {
  JsonFields j;
  j.add("cluster", s.cluster).add("owned_faces", s.owned_faces).add("ghost_faces", s.ghost_faces);
  j.add("frozen_faces", s.frozen_faces).add("interior_faces", s.interior_faces).add("band_faces", s.band_faces);
  j.add("open_hole_faces_to_band", s.handed_open_hole_faces).add("created_vertices", s.created_vertices);
  j.add("rim_vertices", s.rim_vertices).add("pre_vertices_in", s.pre_vertices_in).add("pre_vertices_out", s.pre_vertices_out);
  j.add("pre_rim_vertex_copies", s.pre_rim_vertex_copies).add("pre_context_faces", s.pre_context_faces);
  j.add("pre_skipped_not_manifold", s.pre_skipped_not_manifold).add("pre_guarded_faces", s.pre_guarded_faces);
  j.add("pre_guard_rejections", s.pre_guard_rejections).add("input_intersecting_pairs", s.input_intersecting_pairs);
  j.add("iterations", s.clean.iterations.size()).add("holes_filled", s.clean.created_holes_filled);
  j.add("seconds_load", s.seconds_load).add("seconds_diagnose", s.seconds_diagnose);
  j.add("proven_faces", s.proven_faces);
  j.add("seconds_clean", s.seconds_clean).add("seconds_simplify", s.seconds_simplify);
  return j;
}

JsonFields to_json(const BandResult& b) {
  JsonFields j;
  j.add("faces", b.faces).add("rim_vertices", b.rim_vertices).add("frozen_faces", b.frozen_faces);
  j.add("created_vertices", b.created_vertices).add("holes_filled", b.clean.created_holes_filled);
  j.add("iterations", b.clean.iterations.size());
  return j;
}

JsonFields to_json(const StitchResult& st, const std::string& clean_path) {
  JsonFields j;
  j.add("components", st.components).add("clean_vertices", st.clean_vertices).add("clean_faces", st.clean_faces);
  j.add("stitched_vertices", st.stitched.vertex_count()).add("stitched_faces", st.stitched.face_count());
  j.add("seconds_components", st.seconds_components).add("seconds_write", st.seconds_write).add("path", clean_path);
  return j;
}

JsonFields to_json(const PiecewiseResult& pw, uint64_t vertices_in) {
  JsonFields j;
  j.add("vertices_in", vertices_in).add("vertices_out", pw.mesh.vertex_count()).add("pieces", pw.pieces);
  j.add("pieces_simplified", pw.pieces_simplified).add("pieces_not_manifold", pw.pieces_not_manifold);
  j.add("wall_vertex_copies", pw.wall_vertex_copies);
  return j;
}

JsonFields to_json(const LevelOutcome& o) {
  JsonFields j;
  j.add("vertices", o.vertices).add("faces", o.faces).add("max_error_percent", o.max_error_percent);
  j.add("mean_error_percent", o.mean_error_percent).add("repaired", o.repaired).add("clean", o.clean).add("path", o.path);
  return j;
}

std::string log_text(const ClusterSummary& s) {
  std::ostringstream log;
  log << "cluster " << s.cluster << ": " << s.owned_faces << " faces + " << s.ghost_faces << " ghosts, " << s.frozen_faces
      << " frozen; " << s.interior_faces << " interior faces cleaned (" << s.created_vertices << " vertices created), "
      << s.band_faces << " to the band";
  if (s.handed_open_hole_faces) log << " (" << s.handed_open_hole_faces << " around a hole its clean left open)";
  log << "; pre-simplified " << s.pre_vertices_in << " -> " << s.pre_vertices_out << " vertices";
  if (s.pre_skipped_not_manifold) log << " (skipped: not manifold)";
  if (s.pre_guarded_faces)
    log << " (rerun with the intersection guard: " << s.pre_guarded_faces << " faces watched, " << s.pre_guard_rejections
        << " collapses rejected)";
  log << "; " << s.seconds_load + s.seconds_diagnose + s.seconds_clean + s.seconds_simplify << " s\n";
  return log.str();
}

std::string log_text(const BandResult& b) {
  std::ostringstream log;
  log << "band: " << b.faces << " faces (" << b.frozen_faces << " frozen at " << b.rim_vertices
      << " rim vertices) cleaned in " << b.seconds << " s, " << b.clean.created_holes_filled << " holes filled\n";
  return log.str();
}

void report_clean_log(RunReporter& report, const std::string& input, const CleanLog& clean, double seconds) {
  // One JSON object per line: the clean log's own line breaks go (it has no strings with one).
  std::string cl = clean_log_json(input, clean);
  cl.erase(std::remove(cl.begin(), cl.end(), '\n'), cl.end());
  report.routine("clean", seconds, JsonFields().raw("log", cl));
  report.log() << clean_log_text(input, clean);
}

void write_run_logs(RunReporter& report, const std::filesystem::path& out_dir, const std::string& stem,
                      const std::string& status, RunResult& r) {
  r.status = status;
  report.between_stages_line();
  r.seconds = report.elapsed();
  report.routine("run", r.seconds, JsonFields().add("clusters", r.clusters).add("status", r.status));
  report.log() << "status: " << r.status << "\n"
               << "run: " << r.seconds << " s, peak RSS " << byte_text(peak_rss_bytes()) << ", " << r.clusters
               << " cluster(s)\n";
  r.log_text = report.text();
  r.log_json_lines = report.json_lines();
  std::string jl;
  for (const auto& l : r.log_json_lines) jl += l + "\n";
  write_text_atomic((out_dir / (stem + ".log")).string(), r.log_text);
  write_text_atomic((out_dir / (stem + ".log.jsonl")).string(), jl);
  write_text_atomic((out_dir / (stem + ".status")).string(), r.status + "\n");
}

}  // namespace gravifix
