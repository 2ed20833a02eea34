#include "run_plan.hpp"

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "kd_cells.hpp"
#include "levels.hpp"
#include "mesh/vertex_extent.hpp"
#include "stream/mesh_formats.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"
#include "core/errors.hpp"
#include "stream/json_text.hpp"
#include "stream/ply_reader.hpp"

namespace gravifix {

namespace fs = std::filesystem;

namespace {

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
// Vertices read between two hand-backs of the mapped input's pages while measuring its extent.
constexpr uint64_t kExtentSlice = uint64_t(1) << 20;

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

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

// Before this run makes a temporary: the dead runs' go, and this run's are claimed (run_lock.hpp).
void claim_temporaries(const fs::path& out_folder, const fs::path& temp_parent, RunInput& run, RunReporter& report) {
  std::error_code ec_ignored;
  fs::create_directories(temp_parent, ec_ignored);  // a --temp-dir not there yet
  std::vector<std::string> reclaimed = reclaim_dead_temporaries(temp_parent.string());
  if (!fs::equivalent(out_folder, temp_parent, ec_ignored)) {
    for (const std::string& n : reclaim_dead_temporaries(out_folder.string())) reclaimed.push_back(n);
    run.lock_out = std::make_unique<RunLock>(out_folder.string());
  }
  run.lock_temp = std::make_unique<RunLock>(temp_parent.string());
  if (reclaimed.empty()) return;
  report.log() << "removed " << reclaimed.size() << " temporaries of runs that are gone:";
  for (const std::string& n : reclaimed) report.log() << " " << n;
  report.log() << "\n";
  std::string names;
  for (const std::string& n : reclaimed) names += (names.empty() ? "" : ", ") + json_string(n);
  report.routine("reclaim", 0, JsonFields().raw("removed", "[" + names + "]"));
}

}  // namespace

uint64_t run_memory_floor(uint64_t vertices, uint64_t faces) {
  return kProcessBytes + kMinBufferBytes + vertices * kFloorBytesPerVertex +
         std::min(faces, kMinClusterFaces) * kClusterBytesPerFace;
}

RunFiles run_files(const std::string& input, const RunOptions& opt) {
  RunFiles f;
  f.input = input;
  f.out_dir = opt.out_dir.empty() ? fs::path(input).parent_path() : fs::path(opt.out_dir);
  f.stem = fs::path(input).stem().string();
  f.name = fs::path(input).filename().string();
  f.temp_parent = opt.temp_dir.empty() ? (f.out_dir.empty() ? fs::path(".") : f.out_dir) : fs::path(opt.temp_dir);
  f.clean_path = (f.out_dir / (f.stem + "_clean.ply")).string();
  return f;
}

RunPlan plan_run(uint64_t nv, uint64_t nf_declared, const RunOptions& opt, uint64_t attribute_bytes) {
  RunPlan p;
  p.attribute_bytes = attribute_bytes;
  p.recompute_normals = opt.recompute_normals;
  const uint64_t cluster_bytes_per_face = kClusterBytesPerFace + attribute_bytes;
  p.vertices = nv;
  p.face_records = nf_declared;
  p.memory_budget = opt.memory_budget;
  p.targets = opt.targets;
  p.min_vertices = opt.min_vertices;
  p.measure_error = opt.measure_error;
  p.max_iterations = opt.max_iterations;
  p.fixed_cluster_faces = opt.cluster_faces != 0;
  p.threads = opt.threads ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
  const uint64_t fixed = nv * kBytesPerVertex;
  p.for_clusters = opt.memory_budget > fixed ? (opt.memory_budget - fixed) * 6 / 10 : opt.memory_budget / 4;
  p.cluster_faces = opt.cluster_faces;
  if (p.cluster_faces == 0)
    p.cluster_faces = std::max<uint64_t>(kMinClusterFaces, p.for_clusters / (kPlannedInFlight * cluster_bytes_per_face));
  // At most 2^16 clusters (per-cluster buffers and files; tiny --cluster-faces on a big scan).
  p.clusters = static_cast<uint32_t>(
      std::clamp<uint64_t>((nf_declared + p.cluster_faces - 1) / p.cluster_faces, 1, uint64_t(kMaxCells)));
  p.in_flight = static_cast<unsigned>(std::clamp<uint64_t>(
      p.for_clusters / std::max<uint64_t>(1, std::min(p.cluster_faces, nf_declared) * cluster_bytes_per_face), 1, p.threads));
  p.buffer_bytes = std::min<uint64_t>(uint64_t(256) << 20, std::max<uint64_t>(kMinBufferBytes, opt.memory_budget / 16));
  for (uint64_t t : opt.targets)
    if (t < nv) p.largest_target = std::max(p.largest_target, t);
  return p;
}

double RunPlan::planned_keep(uint32_t nc) const {
  // The interiors keep enough vertices for the global pass to reach every target with room to
  // choose (2.5x the largest level), as far as the global pass fits 60 % of the budget (it costs
  // about kGlobalBytesPerVertex), never under 1.1x the largest level; the band stays at full
  // resolution until the piecewise pass before the global one.
  if (nc == 1 || largest_target == 0 || vertices < min_vertices) return 0;
  const double fits = 0.6 * double(memory_budget) / double(kGlobalBytesPerVertex + 2 * attribute_bytes);
  return std::max(1.1 * double(largest_target), std::min(2.5 * double(largest_target), fits));
}

uint64_t RunPlan::global_keep(uint32_t nc) const { return static_cast<uint64_t>(planned_keep(nc)); }

ClusterPlan RunPlan::cluster_plan(uint32_t nc) const {
  ClusterPlan c;
  c.single = nc == 1;
  c.max_iterations = max_iterations;
  if (const double keep = planned_keep(nc); keep > 0) c.keep_ratio = std::min(1.0, keep / double(vertices));
  return c;
}

uint32_t RunPlan::verify_cells(uint64_t clean_faces, uint32_t nc) const {
  // Verification needs less per face than cleaning: as many cells as the clusters had, or more
  // when the budget's share for clusters in flight asks for more.
  if (fixed_cluster_faces) return nc;
  const uint64_t verify_faces = std::max<uint64_t>(100000, for_clusters / (threads * kVerifyBytesPerFace));
  return static_cast<uint32_t>(std::clamp<uint64_t>((clean_faces + verify_faces - 1) / verify_faces, nc, uint64_t(kMaxCells)));
}

RunInput map_and_plan(const RunFiles& files, const RunOptions& opt, RunReporter& report) {
  report.progress("map", 0, 1);
  take_stage_peak();
  const auto t0 = Clock::now();
  const std::string& input = files.input;
  const PlyHeader header = read_ply_header(input);
  const fs::path out_folder = files.out_dir.empty() ? fs::path(".") : files.out_dir;
  preflight(input, header, files.temp_parent, out_folder);
  RunInput run;
  run.files = files;
  claim_temporaries(out_folder, files.temp_parent, run, report);
  run.temp = std::make_unique<TempFolder>(files.temp_parent.string(), "." + files.stem + ".gravifix-run");
  run.mesh = std::make_unique<MappedPly>(input, run.temp->path(), opt.converted_input);
  const MappedPly& in = *run.mesh;
  if (!in.has_faces()) throw InputError(input + ": is a point cloud (no faces): there is no surface to clean");
  // Refused before any stage spends quadratic time on garbage (mesh/vertex_extent.hpp). The pass
  // reads every vertex record: their pages go back every 1M vertices, or the whole vertex section
  // would stay resident (12 B per vertex: 1.2 GB at 100M vertices, more than any later stage).
  uint64_t next_release = 0;  // two ascending passes: the sample's, then every vertex's
  const VertexExtent extent = measure_vertex_extent(in.vertex_count(), [&](uint64_t v, double p[3]) {
    if (v >= next_release || v + kExtentSlice < next_release) in.release_pages(), next_release = v + kExtentSlice;
    in.position(v, p);
  });
  in.release_pages();
  if (extent.misread()) throw InputError(misread_message(input, extent));
  run.faces = std::make_unique<FaceAttributeTable>(in, run.temp->path());
  // A face's attributes are held where its vertices' are (a cluster, the stitched mesh, a level),
  // about two faces per vertex: counted as vertex bytes.
  const uint64_t face_bytes = 2 * uint64_t(run.faces->layout().stride);
  run.plan = plan_run(in.vertex_count(), in.face_records(), opt, run_attributes(in).stride + face_bytes);
  const RunPlan& p = run.plan;
  JsonFields j;
  j.add("vertices", p.vertices).add("face_records", p.face_records).add("spilled", in.spilled());
  j.add("clusters_planned", p.clusters).add("cluster_faces", p.cluster_faces).add("clusters_in_flight", p.in_flight);
  j.add("memory_budget", p.memory_budget);
  // An STL or OBJ: converted by this run, or read from the PLY an earlier read left (batch).
  if (mesh_format_of(input) != MeshFormat::ply) j.add("converted", std::string(opt.converted_input.empty() ? "here" : "reused"));
  if (p.attribute_bytes) j.add("vertex_attribute_bytes", p.attribute_bytes);
  if (face_bytes) j.add("face_attribute_bytes", run.faces->layout().stride);
  report.step("map", since(t0), j, take_stage_peak());
  return run;
}

}  // namespace gravifix
