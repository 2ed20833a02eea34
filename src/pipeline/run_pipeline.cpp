#include "run_pipeline.hpp"

#include <sys/resource.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "chunk_store.hpp"
#include "cluster_stage.hpp"
#include "level_error.hpp"
#include "levels.hpp"
#include "mesh/clean_report.hpp"
#include "mesh/status_string.hpp"
#include "mesh/vertex_extent.hpp"
#include "parked_mesh.hpp"
#include "partition.hpp"
#include "piecewise_simplify.hpp"
#include "run_lock.hpp"
#include "simplify/qem_simplify.hpp"
#include "stage_peak.hpp"
#include "stitch_stage.hpp"
#include "stream/atomic_write.hpp"
#include "stream/errors.hpp"
#include "stream/json_text.hpp"
#include "stream/mapped_file.hpp"
#include "stream/ply_reader.hpp"
#include "test_pause.hpp"
#include "verify_output.hpp"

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

// Planning figures (bytes per face of a cluster in flight: its mesh, the clean loop's work arrays,
// the intersection search and the pre-simplification), measured on the 4M-face sample: the
// in-core clean peaks at ~160 B/face, the QEM pass at ~150 B/face; 300 leaves headroom.
constexpr uint64_t kClusterBytesPerFace = 300;
// Per input vertex held for the whole run: the owner state (4 B) of the partition, with its
// union-find over shells (4 B) while partitioning and the stitch's union-find and output ids (8 B)
// later; flags are bits, welds a sparse list.
constexpr uint64_t kBytesPerVertex = 8;
// The global QEM pass, per vertex of the stitched mesh (measured: 1.0 GiB peak for the 2M-vertex
// stitched mesh of the 4M-face scan, ~500 B per vertex).
constexpr uint64_t kGlobalBytesPerVertex = 500;
// The smallest cluster the run plans (faces), the partition's smallest buffer, and the process
// before any mesh (code, TBB and Embree's arenas, the maps' page tables).
constexpr uint64_t kMinClusterFaces = 100000;
constexpr uint64_t kMinBufferBytes = uint64_t(16) << 20;
constexpr uint64_t kProcessBytes = uint64_t(64) << 20;
// What a run at its floor holds per input vertex beyond the clusters: the tables above, the stitched
// mesh and the input's mapped pages in use. Measured at a budget near the floor: the 4M-face
// sample (2M vertices) peaks at 175 MiB with a 130 MiB budget, the 1M-face one at 106 MiB with 98.
constexpr uint64_t kFloorBytesPerVertex = 40;
// Verifying the written clean mesh, per face of a cluster in flight (its local mesh, diagnosis and
// intersection search; measured at 27M faces: ~200 B/face).
constexpr uint64_t kVerifyBytesPerFace = 200;
// The clusters are sized for this many in flight, whatever the machine: the cut decides the
// result, so it must come from the input and the budget only (the same bytes on a laptop and on a
// 32-core server); the thread count then decides how many of them run at once (at most this
// many, each with its own parallel loops inside). Planned for 4 in flight, the 27M sample was cut
// into 77 clusters instead of 39: 18 % more time and a coarser 1M level (max error 0.0025 %
// against 0.0013 %).
constexpr uint64_t kPlannedInFlight = 2;


void add_counts(MeshDiagnosis& a, const MeshDiagnosis& b) {
  a.boundary_edges += b.boundary_edges;
  a.nonmanifold_edges += b.nonmanifold_edges;
  a.nonmanifold_vertices += b.nonmanifold_vertices;
  a.inconsistent_edges += b.inconsistent_edges;
  a.degenerate_faces += b.degenerate_faces;
  a.repeated_index_faces += b.repeated_index_faces;
  a.duplicate_vertices += b.duplicate_vertices;
  a.duplicate_faces += b.duplicate_faces;
  a.area += b.area;
}

// The clean log of the whole scan, from the clusters', the band's and the stitch's.
void add_clean_log(CleanLog& total, const CleanLog& c) {
  total.repeated_index_faces_dropped += c.repeated_index_faces_dropped;
  total.duplicate_faces_dropped += c.duplicate_faces_dropped;
  total.nonmanifold_edge_faces_dropped += c.nonmanifold_edge_faces_dropped;
  total.rim_edges_made_native += c.rim_edges_made_native;
  total.nonmanifold_vertices_split += c.nonmanifold_vertices_split;
  total.faces_flipped += c.faces_flipped;
  total.nonorientable_faces_dropped += c.nonorientable_faces_dropped;
  total.pinch_vertices += c.pinch_vertices;
  total.pinch_faces_removed += c.pinch_faces_removed;
  total.created_holes_filled += c.created_holes_filled;
  total.filled_faces += c.filled_faces;
  total.filled_vertices += c.filled_vertices;
  for (const CleanIteration& it : c.iterations) {
    if (total.iterations.size() < it.index) total.iterations.resize(it.index);
    CleanIteration& t = total.iterations[it.index - 1];
    t.index = it.index;
    t.degenerate_faces += it.degenerate_faces;
    t.topology_defects += it.topology_defects;
    t.intersecting_pairs += it.intersecting_pairs;
    t.faces_removed += it.faces_removed;
    t.holes_filled += it.holes_filled;
    t.faces_added += it.faces_added;
    t.faces_undone += it.faces_undone;
    t.vertices_added += it.vertices_added;
    t.seconds += it.seconds;
  }
}

std::string byte_text(uint64_t b) {
  std::ostringstream s;
  s.precision(3);
  if (b >= (uint64_t(1) << 30)) s << double(b) / double(uint64_t(1) << 30) << " GiB";
  else s << double(b) / double(uint64_t(1) << 20) << " MiB";
  return s.str();
}

// Refuses a run the temporary folder's disk cannot hold: chunk records (16 B per face, ghosts
// included, about 1.2x), the stage outputs (full, pre, band: 16 B per face each) and the ascii
// spill, estimated from the header before anything is written.
void preflight(const std::string& input, const PlyHeader& h, const fs::path& temp_dir, const fs::path& out_dir) {
  uint64_t faces = 0, vertices = 0;
  if (const PlyElement* f = h.element("face")) faces = f->count;
  if (const PlyElement* v = h.element("vertex")) vertices = v->count;
  uint64_t need = faces * 16 * 4 + vertices * 8;
  if (h.format == PlyFormat::ascii) need += vertices * 40 + faces * 13;
  std::error_code ec;
  const fs::space_info sp = fs::space(temp_dir, ec);
  if (!ec && sp.available < need)
    throw IoError(input + ": the temporary folder " + temp_dir.string() + " has " + byte_text(sp.available) +
                  " free; this scan needs about " + byte_text(need) + " of temporary files (use --temp-dir)");
  const uint64_t out_need = faces * 14 + vertices * 28;
  const fs::space_info so = fs::space(out_dir, ec);
  if (!ec && so.available < out_need)
    throw IoError(input + ": the output folder " + out_dir.string() + " has " + byte_text(so.available) +
                  " free; the clean mesh alone needs about " + byte_text(out_need));
}

}  // namespace

uint64_t run_memory_floor(uint64_t vertices, uint64_t faces) {
  return kProcessBytes + kMinBufferBytes + vertices * kFloorBytesPerVertex +
         std::min(faces, kMinClusterFaces) * kClusterBytesPerFace;
}

namespace {

// The whole run; run_pipeline below reports a change of the input as what went wrong.
RunResult run_stages(const std::string& input, const RunOptions& opt) {
  const auto t_start = Clock::now();
  RunResult r;
  if (!opt.out_dir.empty() && !fs::is_directory(opt.out_dir) && fs::is_regular_file(input)) {
    // Made when missing, as `batch` does (not for an input that is not there: its error comes
    // when it is opened).
    std::error_code ec;
    fs::create_directories(opt.out_dir, ec);
    if (ec || !fs::is_directory(opt.out_dir))
      throw IoError(opt.out_dir + ": cannot create the output folder" + (ec ? ": " + ec.message() : std::string()));
  }
  const fs::path out_dir = opt.out_dir.empty() ? fs::path(input).parent_path() : fs::path(opt.out_dir);
  const std::string stem = fs::path(input).stem().string();
  const std::string name = fs::path(input).filename().string();
  std::vector<StepTiming> timings;
  std::ostringstream log;
  // stage_peak: the routine's own peak resident set (take_stage_peak), 0 to leave it out.
  auto json = [&](const std::string& routine, double seconds, const std::string& details, uint64_t stage_peak = 0) {
    std::ostringstream j;
    j << "{\"routine\": " << json_string(routine) << ", \"seconds\": " << json_number(seconds)
      << ", \"peak_rss_bytes\": " << peak_rss_bytes();
    if (stage_peak) j << ", \"stage_peak_rss_bytes\": " << stage_peak;
    if (!details.empty()) j << ", " << details;
    j << "}";
    r.log_json_lines.push_back(j.str());
  };
  std::atomic<double> eta{-1};
  double predicted_total = -1;  // set once clusters finish; later stages count down from it
  auto report = [&](const std::string& stage, uint64_t done, uint64_t total) {
    if (done == 0) pause_if_asked(stage);
    if (!opt.progress) return;
    RunProgress p;
    p.stage = stage;
    p.done = done;
    p.total = total;
    p.elapsed_seconds = since(t_start);
    if (predicted_total > 0 && stage != "clusters") eta = std::max(0.0, predicted_total - p.elapsed_seconds);
    p.eta_seconds = eta;
    opt.progress(p);
  };

  // --- 1. map ----------------------------------------------------------------------------------------
  report("map", 0, 1);
  take_stage_peak();
  auto t0 = Clock::now();
  const PlyHeader header = read_ply_header(input);
  const fs::path temp_parent = opt.temp_dir.empty() ? (out_dir.empty() ? fs::path(".") : out_dir) : fs::path(opt.temp_dir);
  preflight(input, header, temp_parent, out_dir.empty() ? fs::path(".") : out_dir);
  // Before this run makes a temporary: the dead runs' go, and this run's are claimed (run_lock.hpp).
  std::error_code ec_ignored;
  const fs::path out_folder = out_dir.empty() ? fs::path(".") : out_dir;
  fs::create_directories(temp_parent, ec_ignored);  // a --temp-dir not there yet
  std::vector<std::string> reclaimed = reclaim_dead_temporaries(temp_parent.string());
  std::optional<RunLock> lock_out;
  if (!fs::equivalent(out_folder, temp_parent, ec_ignored)) {
    for (const std::string& n : reclaim_dead_temporaries(out_folder.string())) reclaimed.push_back(n);
    lock_out.emplace(out_folder.string());
  }
  const RunLock lock_temp(temp_parent.string());
  if (!reclaimed.empty()) {
    log << "removed " << reclaimed.size() << " temporaries of runs that are gone:";
    for (const std::string& n : reclaimed) log << " " << n;
    log << "\n";
    std::string names;
    for (const std::string& n : reclaimed) names += (names.empty() ? "" : ", ") + json_string(n);
    json("reclaim", 0, "\"removed\": [" + names + "]");
  }
  TempFolder temp(temp_parent.string(), "." + stem + ".gravifix-run");
  MappedPly in(input, temp.path());
  if (!in.has_faces()) throw InputError(input + ": is a point cloud (no faces): there is no surface to clean");
  // Refused before any stage spends quadratic time on garbage (mesh/vertex_extent.hpp).
  const VertexExtent extent = measure_vertex_extent(in.vertex_count(), [&](uint64_t v, double p[3]) { in.position(v, p); });
  if (extent.misread()) throw InputError(misread_message(input, extent));
  const unsigned threads = opt.threads ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
  const uint64_t nv = in.vertex_count(), nf_declared = in.face_records();
  const uint64_t fixed = nv * kBytesPerVertex;
  // The vertex attributes are read from the map where needed, never held per input vertex; a
  // cluster holds them twice per vertex (its mesh and its clean result: about once per face), the
  // global pass twice per vertex (the stitched mesh and a level).
  const uint64_t attribute_bytes = run_attributes(in).stride;
  const uint64_t cluster_bytes_per_face = kClusterBytesPerFace + attribute_bytes;
  const uint64_t global_bytes_per_vertex = kGlobalBytesPerVertex + 2 * attribute_bytes;
  const uint64_t for_clusters = opt.memory_budget > fixed ? (opt.memory_budget - fixed) * 6 / 10 : opt.memory_budget / 4;
  uint64_t cluster_faces = opt.cluster_faces;
  if (cluster_faces == 0) cluster_faces = std::max<uint64_t>(kMinClusterFaces, for_clusters / (kPlannedInFlight * cluster_bytes_per_face));
  // At most 2^16 clusters (per-cluster buffers and files; tiny --cluster-faces on a big scan).
  const uint32_t clusters = static_cast<uint32_t>(
      std::clamp<uint64_t>((nf_declared + cluster_faces - 1) / cluster_faces, 1, uint64_t(kMaxCells)));
  const unsigned in_flight = static_cast<unsigned>(std::clamp<uint64_t>(
      for_clusters / std::max<uint64_t>(1, std::min(cluster_faces, nf_declared) * cluster_bytes_per_face), 1, threads));
  json("map", since(t0), "\"vertices\": " + std::to_string(nv) + ", \"face_records\": " + std::to_string(nf_declared) +
                             ", \"spilled\": " + (in.spilled() ? "true" : "false") + ", \"clusters_planned\": " +
                             std::to_string(clusters) + ", \"cluster_faces\": " + std::to_string(cluster_faces) +
                             ", \"clusters_in_flight\": " + std::to_string(in_flight) +
                             ", \"memory_budget\": " + std::to_string(opt.memory_budget) +
                             (attribute_bytes ? ", \"vertex_attribute_bytes\": " + std::to_string(attribute_bytes) : std::string()),
       take_stage_peak());
  timings.push_back({"map", since(t0)});

  // --- 2. partition -----------------------------------------------------------------------------------
  report("partition", 0, 1);
  t0 = Clock::now();
  PartitionOptions po;
  po.clusters = clusters;
  po.keep_largest_component = clusters > 1;
  po.keep_vertex_owner = false;  // the clusters need only the shared bits
  po.buffer_bytes = std::min<uint64_t>(uint64_t(256) << 20, std::max<uint64_t>(kMinBufferBytes, opt.memory_budget / 16));
  Partition part = partition_mesh(in, po, temp.path());
  in.release_pages();
  in.check_unchanged();
  // Faces in the header but no usable triangle: refused as `clean` refuses it, before anything
  // is written (the chunk folder goes with `temp`).
  if (part.stats.faces.triangles == part.stats.faces_at_nonfinite)
    throw no_usable_triangle_error(input, part.stats.faces.records, part.stats.faces.faces_too_short,
                                   part.stats.faces.invalid_faces, part.stats.faces_at_nonfinite);
  const uint32_t nc = part.cells->cell_count();
  r.clusters = nc;
  const PartitionStats& ps = part.stats;
  json("partition", since(t0),
       "\"clusters\": " + std::to_string(nc) + ", \"triangles\": " + std::to_string(ps.triangles) +
           ", \"ghost_records\": " + std::to_string(ps.ghost_records) + ", \"vertices_welded\": " +
           std::to_string(ps.vertices_welded) + ", \"shells\": " + std::to_string(ps.shells) +
           ", \"components_joined\": " + std::to_string(ps.components_joined) + ", \"vertices_snapped\": " +
           std::to_string(ps.vertices_snapped) + ", \"join_tolerance\": " + json_number(ps.join_tolerance) +
           ", \"join_candidate_faces\": " + std::to_string(ps.join_candidate_faces) +
           ", \"join_skipped_components\": " + std::to_string(ps.join_skipped_components) +
           ", \"seconds_vertices\": " + json_number(ps.seconds_vertices) + ", \"seconds_weld\": " +
           json_number(ps.seconds_weld) + ", \"seconds_faces\": " + json_number(ps.seconds_faces),
       take_stage_peak());
  timings.push_back({"partition", since(t0)});
  log << "gravifix run " << input << ": " << nv << " vertices, " << ps.triangles << " triangles; " << nc
      << " cluster(s) of about " << (ps.triangles + nc - 1) / nc << " faces (" << ps.ghost_records
      << " ghost faces), " << in_flight << " in flight, memory budget " << byte_text(opt.memory_budget) << "\n";

  // --- 3. clusters, in parallel -------------------------------------------------------------------------
  t0 = Clock::now();
  uint64_t target_max = 0;
  for (uint64_t t : opt.targets)
    if (t < nv) target_max = std::max(target_max, t);
  ClusterPlan plan;
  plan.single = nc == 1;
  plan.max_iterations = opt.max_iterations;
  // The interiors keep enough vertices for the global pass to reach every target with room to
  // choose (2.5x the largest level), as far as the global pass fits 60 % of the budget (it costs
  // about kGlobalBytesPerVertex), never under 1.1x the largest level; the band stays at full
  // resolution until the piecewise pass before the global one.
  uint64_t global_keep = 0;  // vertices the global pass is planned to start from (0: no plan)
  if (!plan.single && target_max > 0 && nv >= opt.min_vertices) {
    const double fits = 0.6 * double(opt.memory_budget) / double(global_bytes_per_vertex);
    const double keep = std::max(1.1 * double(target_max), std::min(2.5 * double(target_max), fits));
    plan.keep_ratio = std::min(1.0, keep / double(nv));
    global_keep = static_cast<uint64_t>(keep);
  }
  const std::size_t buf = std::max<std::size_t>(1 << 16, po.buffer_bytes / (4 * std::max<uint32_t>(1, nc)));
  ChunkStore full(temp.path(), "full", nc, buf), pre(temp.path(), "pre", nc, buf), band(temp.path(), "band", nc, buf),
      rim(temp.path(), "rim", nc, 1 << 16), created(temp.path(), "created", nc, 1 << 16),
      native(temp.path(), "native", nc, 1 << 16), created_attributes(temp.path(), "created_attributes", nc, 1 << 16);
  ClusterStores stores{&full, &pre, &band, &rim, &created, &native, &created_attributes};
  std::vector<ClusterSummary> summaries(nc);
  std::atomic<uint32_t> done{0};
  std::mutex progress_lock;
  report("clusters", 0, nc);
  tbb::task_arena arena(static_cast<int>(in_flight));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, nc, 1), [&](const tbb::blocked_range<uint32_t>& range) {
      for (uint32_t c = range.begin(); c < range.end(); ++c) {
        // Isolated: a thread waiting inside the cluster's own parallel loops must not start
        // another cluster, or more clusters than planned would be in memory at once.
        tbb::this_task_arena::isolate([&] { summaries[c] = process_cluster(in, part, c, plan, stores); });
        part.chunks->remove(c);
        trim_heap();
        in.release_pages();  // the vertices it read; others fault in again from the page cache
        const uint32_t d = ++done;
        std::lock_guard<std::mutex> lock(progress_lock);
        const double el = since(t0);
        // After the clusters, the rest of a run took about 1.7x the cluster stage (27M faces,
        // docs/benchmarks.md): the estimate of the whole run follows from the clusters' pace.
        predicted_total = (since(t_start) - el) + el / d * nc * 2.7;
        eta = std::max(0.0, predicted_total - since(t_start));
        report("clusters", d, nc);
      }
    });
  });
  full.flush(), pre.flush(), band.flush(), rim.flush(), created.flush(), native.flush(), created_attributes.flush();
  in.release_pages();
  in.check_unchanged();
  std::vector<uint64_t> created_per_cluster(nc);
  for (uint32_t c = 0; c < nc; ++c) created_per_cluster[c] = summaries[c].created_vertices;
  const double cluster_seconds = since(t0);
  timings.push_back({"clusters", cluster_seconds});
  json("clusters", cluster_seconds, "\"clusters\": " + std::to_string(nc) + ", \"in_flight\": " + std::to_string(in_flight),
       take_stage_peak());
  for (const ClusterSummary& s : summaries) {
    std::ostringstream j;
    j << "\"cluster\": " << s.cluster << ", \"owned_faces\": " << s.owned_faces << ", \"ghost_faces\": " << s.ghost_faces
      << ", \"frozen_faces\": " << s.frozen_faces << ", \"interior_faces\": " << s.interior_faces
      << ", \"band_faces\": " << s.band_faces << ", \"open_hole_faces_to_band\": " << s.handed_open_hole_faces
      << ", \"created_vertices\": " << s.created_vertices
      << ", \"rim_vertices\": " << s.rim_vertices << ", \"pre_vertices_in\": " << s.pre_vertices_in
      << ", \"pre_vertices_out\": " << s.pre_vertices_out << ", \"pre_skipped_not_manifold\": "
      << (s.pre_skipped_not_manifold ? "true" : "false") << ", \"pre_guarded_faces\": " << s.pre_guarded_faces
      << ", \"pre_guard_rejections\": " << s.pre_guard_rejections << ", \"input_intersecting_pairs\": "
      << s.input_intersecting_pairs << ", \"iterations\": " << s.clean.iterations.size()
      << ", \"holes_filled\": " << s.clean.created_holes_filled << ", \"seconds_load\": " << json_number(s.seconds_load)
      << ", \"seconds_diagnose\": " << json_number(s.seconds_diagnose) << ", \"seconds_clean\": "
      << json_number(s.seconds_clean) << ", \"seconds_simplify\": " << json_number(s.seconds_simplify);
    json("cluster", s.seconds_load + s.seconds_diagnose + s.seconds_clean + s.seconds_simplify, j.str());
  }
  if (nc > 1 || opt.cluster_faces)
    for (const ClusterSummary& s : summaries)
      log << "cluster " << s.cluster << ": " << s.owned_faces << " faces + " << s.ghost_faces << " ghosts, "
          << s.frozen_faces << " frozen; " << s.interior_faces << " interior faces cleaned (" << s.created_vertices
          << " vertices created), " << s.band_faces << " to the band"
          << (s.handed_open_hole_faces ? " (" + std::to_string(s.handed_open_hole_faces) + " around a hole its clean left open)" : "")
          << "; pre-simplified " << s.pre_vertices_in << " -> "
          << s.pre_vertices_out << " vertices" << (s.pre_skipped_not_manifold ? " (skipped: not manifold)" : "")
          << (s.pre_guarded_faces ? " (rerun with the intersection guard: " + std::to_string(s.pre_guarded_faces) +
                                        " faces watched, " + std::to_string(s.pre_guard_rejections) + " collapses rejected)"
                                  : "")
          << "; " << s.seconds_load + s.seconds_diagnose + s.seconds_clean + s.seconds_simplify << " s\n";
  // The input's diagnosis, each element counted once; shells and loops joined globally.
  CleanLog total;
  MeshDiagnosis& din = total.input;
  din.vertices = nv;
  din.faces = ps.faces.triangles;
  din.shells = ps.shells;
  din.invalid_vertices = ps.nonfinite_vertices;
  std::vector<std::pair<uint32_t, uint32_t>> input_boundary;
  for (ClusterSummary& s : summaries) {
    add_counts(din, s.input);
    total.input_intersecting_pairs += s.input_intersecting_pairs;
    input_boundary.insert(input_boundary.end(), s.input_boundary.begin(), s.input_boundary.end());
    s.input_boundary = {};
    add_clean_log(total, s.clean);
  }
  din.duplicate_vertices = ps.vertices_welded;
  din.boundary_loops = count_edge_loops(input_boundary);
  input_boundary = {};
  total.vertices_welded = ps.vertices_welded;
  total.invalid_vertices_dropped = ps.nonfinite_vertices;
  total.invalid_faces_dropped = ps.faces.invalid_faces + ps.faces_at_nonfinite;
  for (const auto& [faces, area] : ps.dropped_components) total.removed_components.push_back({faces, area});
  if (plan.single) {
    const CleanLog& c = summaries[0].clean;
    total.components_in = c.components_in;
    total.components_joined = c.components_joined;
    total.vertices_snapped = c.vertices_snapped;
    total.join_tolerance = c.join_tolerance;
    total.median_edge_length = c.median_edge_length;
    total.removed_components.insert(total.removed_components.end(), c.removed_components.begin(),
                                    c.removed_components.end());
  } else {  // the partition joined and selected the components
    total.components_in = ps.shells;
    total.components_joined = ps.components_joined;
    total.vertices_snapped = ps.vertices_snapped;
    total.join_tolerance = ps.join_tolerance;
    total.median_edge_length = ps.median_edge_length;
  }
  const uint64_t components_in = total.components_in;  // ps goes with the partition below
  const std::unique_ptr<KdCells> cells = std::move(part.cells);
  part = Partition();
  trim_heap();

  // --- 4. band, stitch, write the clean mesh ---------------------------------------------------------------
  report("band and stitch", 0, 1);
  t0 = Clock::now();
  r.clean_path = (out_dir / (stem + "_clean.ply")).string();
  const std::vector<std::string> comments = {
      "gravifix run: clean mesh of " + name,
      "face property 'filled' = 1 marks faces made by filling holes that cleaning created"};
  StitchResult st = stitch_and_write(in, *cells, nc, stores, created_per_cluster, opt.max_iterations, r.clean_path, comments,
                                     opt.recompute_normals);
  trim_heap();
  add_clean_log(total, st.band_clean);
  total.components_in = components_in;  // not the band's
  total.removed_components.insert(total.removed_components.end(), st.dropped.begin(), st.dropped.end());
  json("band", st.seconds_band, "\"faces\": " + std::to_string(st.band_faces) + ", \"rim_vertices\": " +
                                    std::to_string(st.band_rim_vertices) + ", \"frozen_faces\": " +
                                    std::to_string(st.band_frozen_faces) + ", \"created_vertices\": " +
                                    std::to_string(st.band_created_vertices) + ", \"holes_filled\": " +
                                    std::to_string(st.band_clean.created_holes_filled) + ", \"iterations\": " +
                                    std::to_string(st.band_clean.iterations.size()),
       st.peak_band);
  json("stitch and write clean", st.seconds_components + st.seconds_write + st.seconds_stitch,
       "\"components\": " + std::to_string(st.components) + ", \"clean_vertices\": " + std::to_string(st.clean_vertices) +
           ", \"clean_faces\": " + std::to_string(st.clean_faces) + ", \"stitched_vertices\": " +
           std::to_string(st.stitched.vertex_count()) + ", \"stitched_faces\": " + std::to_string(st.stitched.face_count()) +
           ", \"seconds_components\": " + json_number(st.seconds_components) + ", \"seconds_write\": " +
           json_number(st.seconds_write) + ", \"path\": " + json_string(r.clean_path),
       take_stage_peak());
  timings.push_back({"band", st.seconds_band});
  timings.push_back({"stitch and write clean", st.seconds_components + st.seconds_write + st.seconds_stitch});
  if (nc > 1)
    log << "band: " << st.band_faces << " faces (" << st.band_frozen_faces << " frozen at " << st.band_rim_vertices
        << " rim vertices) cleaned in " << st.seconds_band << " s, " << st.band_clean.created_holes_filled
        << " holes filled\n";
  log << "stitched: " << st.components << " component(s), kept the largest: " << st.clean_vertices << " vertices, "
      << st.clean_faces << " faces -> " << r.clean_path << "\n";

  // --- verify the clean mesh as written ---------------------------------------------------------------------
  report("verify", 0, 1);
  t0 = Clock::now();
  // Verification needs less per face than cleaning: as many cells as the clusters had, or more
  // when the budget's share for clusters in flight asks for more.
  const uint64_t verify_faces = std::max<uint64_t>(100000, for_clusters / (threads * kVerifyBytesPerFace));
  const uint32_t verify_cells = opt.cluster_faces ? nc : static_cast<uint32_t>(std::clamp<uint64_t>(
      (st.clean_faces + verify_faces - 1) / verify_faces, nc, uint64_t(kMaxCells)));
  // The stitched mesh waits on disk meanwhile: verification has the most in flight.
  const std::string parked = (fs::path(temp.path()) / "stitched.bin").string();
  park_mesh(st.stitched, parked);
  trim_heap();
  const OutputCheck check = verify_mesh_file(r.clean_path, verify_cells, temp.path(), st.native_edges);
  trim_heap();
  st.stitched = unpark_mesh(parked);
  total.output = check.diagnosis;
  total.output_intersecting_pairs = check.intersecting_pairs;
  total.native_boundary_edges = check.native_edges;
  total.native_boundary_loops = count_edge_loops(st.native_edges);
  total.native_edges_missing = check.native_edges_missing;
  total.unreferenced_vertices_dropped = 0;
  total.open_created_edges =
      open_created_edges(total.output.boundary_edges, total.native_boundary_edges, total.native_edges_missing);
  total.remaining = remaining_checks(total.output, total.output_intersecting_pairs, total.native_edges_missing,
                                     total.open_created_edges);
  total.success = total.remaining.empty();
  timings.push_back({"verify", since(t0)});
  json("verify", since(t0), "\"clusters\": " + std::to_string(check.clusters) + ", \"remaining\": " +
                                std::to_string(total.remaining.size()),
       take_stage_peak());
  total.timings = timings;
  r.clean_ok = total.success;
  {
    // One JSON object per line: the clean log's own line breaks go (it has no strings with one).
    std::string cl = clean_log_json(input, total);
    cl.erase(std::remove(cl.begin(), cl.end(), '\n'), cl.end());
    json("clean", cluster_seconds + st.seconds_band, "\"log\": " + cl);
  }
  log << clean_log_text(input, total);

  // --- 5. the global QEM pass and the levels ----------------------------------------------------------------
  StatusString status = clean_status(total);
  IndexedMesh& S = st.stitched;
  if (st.clean_vertices < opt.min_vertices) {
    log << "clean mesh has " << st.clean_vertices << " vertices, under " << opt.min_vertices << ": no levels made\n";
  } else {
    // The band is in the stitched mesh at full resolution, and it grows with the cluster count:
    // past 1.2x the plan, the stitched mesh is first reduced piece by piece (walls one vertex
    // line wide), so the global pass holds the planned size whatever the scan's.
    if (global_keep > 0 && double(S.vertex_count()) > 1.2 * double(global_keep)) {
      report("simplify in pieces", 0, 1);
      const uint64_t before = S.vertex_count();
      PiecewiseResult pw = simplify_in_pieces(S, *cells, global_keep);
      for (uint32_t& i : pw.original_index) i = st.stitched_clean_index[i];
      st.stitched_clean_index = std::move(pw.original_index);
      S = std::move(pw.mesh);
      trim_heap();
      json("simplify in pieces", pw.seconds,
           "\"vertices_in\": " + std::to_string(before) + ", \"vertices_out\": " + std::to_string(S.vertex_count()) +
               ", \"pieces\": " + std::to_string(pw.pieces) + ", \"pieces_simplified\": " +
               std::to_string(pw.pieces_simplified) + ", \"pieces_not_manifold\": " + std::to_string(pw.pieces_not_manifold),
           take_stage_peak());
      timings.push_back({"simplify in pieces", pw.seconds});
      log << "simplify in pieces: the stitched mesh " << before << " -> " << S.vertex_count() << " vertices in "
          << pw.pieces_simplified << " of " << pw.pieces << " pieces, " << pw.seconds << " s\n";
    }
    report("simplify", 0, 1);
    t0 = Clock::now();
    SimplifyOptions so;
    so.targets = opt.targets;
    so.recompute_normals = opt.recompute_normals;
    std::ostringstream guard_log;
    SimplifyResult sr = simplify_levels(S, so, &guard_log);
    json("simplify", since(t0), "\"input_vertices\": " + std::to_string(S.vertex_count()) + ", \"collapses\": " +
                                    std::to_string(sr.collapses) + ", \"levels\": " + std::to_string(sr.levels.size()) +
                                    ", \"guarded_faces\": " + std::to_string(sr.guarded_faces) +
                                    ", \"intersection_rejections\": " + std::to_string(sr.rejections.intersection),
         take_stage_peak());
    timings.push_back({"simplify", since(t0)});
    log << "simplify: the stitched mesh (" << S.vertex_count() << " vertices, " << S.face_count() << " faces), "
        << sr.collapses << " collapses in " << sr.seconds << " s\n"
        << guard_log.str();
    S = IndexedMesh();
    trim_heap();
    std::vector<LevelOutcome> outcomes;
    std::vector<uint64_t> level_peaks;
    for (std::size_t i = 0; i < sr.levels.size(); ++i) {
      SimplifyLevel& level = sr.levels[i];
      report("level " + level_name(level.target), i, sr.levels.size());
      const std::string path = (out_dir / (stem + "_" + level_name(level.target) + ".ply")).string();
      in.check_unchanged();
      outcomes.push_back(finish_level(nullptr, level, path, name, &st.stitched_clean_index));
      if (outcomes.back().repaired) remake_levels_below(sr.levels, i, so);
      trim_heap();
      level_peaks.push_back(take_stage_peak());
      r.level_paths.push_back(path);
    }
    if (!sr.levels.empty() && opt.measure_error) {
      report("measure error", 0, 1);
      t0 = Clock::now();
      std::vector<const IndexedMesh*> meshes;
      for (const SimplifyLevel& l : sr.levels) meshes.push_back(&l.mesh);
      const std::vector<LevelError> errs = measure_level_errors(r.clean_path, meshes, temp.path());
      for (std::size_t i = 0; i < outcomes.size(); ++i) {
        outcomes[i].set_error(errs[i].max_percent(), errs[i].mean_percent());
        outcomes[i].compare_seconds = since(t0) / double(outcomes.size());
      }
      timings.push_back({"measure error", since(t0)});
      json("measure error", since(t0), "\"levels\": " + std::to_string(errs.size()), take_stage_peak());
      if (!errs.empty())
        log << "level errors against the clean mesh as written: " << errs[0].clean_samples << " clean samples ("
            << (errs[0].centroids_sampled ? "vertices and face centroids" : "vertices") << "), in " << since(t0)
            << " s\n";
    } else {
      for (LevelOutcome& o : outcomes) o.set_error(-1, -1);
    }
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      const LevelOutcome& o = outcomes[i];
      json("level " + o.name, o.check_seconds + o.write_seconds + o.compare_seconds,
           "\"vertices\": " + std::to_string(o.vertices) + ", \"faces\": " + std::to_string(o.faces) +
               ", \"max_error_percent\": " + json_number(o.max_error_percent) + ", \"mean_error_percent\": " +
               json_number(o.mean_error_percent) + ", \"repaired\": " + (o.repaired ? "true" : "false") +
               ", \"clean\": " + (o.clean ? "true" : "false") + ", \"path\": " + json_string(o.path),
           level_peaks[i]);
      log << o.log_line() << "\n";
      if (!o.clean) r.levels_ok = false;
      status.fields.push_back(o.status);
    }
  }
  r.status = status.str();
  r.seconds = since(t_start);
  json("run", r.seconds, "\"clusters\": " + std::to_string(r.clusters) + ", \"status\": " + json_string(r.status));
  log << "status: " << r.status << "\n"
      << "run: " << r.seconds << " s, peak RSS " << byte_text(peak_rss_bytes()) << ", " << r.clusters << " cluster(s)\n";
  r.log_text = log.str();
  std::string jl;
  for (const auto& l : r.log_json_lines) jl += l + "\n";
  in.check_unchanged();
  write_text_atomic((out_dir / (stem + ".log")).string(), r.log_text);
  write_text_atomic((out_dir / (stem + ".log.jsonl")).string(), jl);
  write_text_atomic((out_dir / (stem + ".status")).string(), r.status + "\n");
  report("done", 1, 1);
  return r;
}

}  // namespace

RunResult run_pipeline(const std::string& input, const RunOptions& opt) {
  // Each stage that read the input checks it (in.check_unchanged) before its results are used or
  // written. But the zero pages a truncation leaves (stream/input_watch.hpp) read as garbage that
  // other checks may trip over first: whatever a stage threw, a change of the input is the error.
  const std::string before = file_identity(input);
  try {
    return run_stages(input, opt);
  } catch (const InputChangedError&) {
    throw;
  } catch (...) {
    if (take_read_fault(input))
      throw InputChangedError(input, "a read of it failed: it was truncated or the disk returned a read error");
    if (!before.empty() && file_identity(input) != before) throw InputChangedError(input, "it was modified or replaced");
    throw;
  }
}

}  // namespace gravifix
