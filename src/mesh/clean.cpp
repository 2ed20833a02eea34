// The cleaning pipeline driver: stages in order, compaction, and the verification of the result
// with the same diagnostics `diagnose --intersections` runs.
#include "clean.hpp"

#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <unordered_map>

#include "clean_work.hpp"
#include "core/errors.hpp"
#include "self_intersections.hpp"
#include "spatial_order.hpp"
#include "vertex_normals.hpp"

namespace gravifix {

using namespace clean_detail;

namespace {

class Clock {
 public:
  explicit Clock(std::vector<StepTiming>& out) : out_(out), t0_(std::chrono::steady_clock::now()) {}
  void lap(const char* step) {
    const auto t = std::chrono::steady_clock::now();
    out_.push_back({step, std::chrono::duration<double>(t - t0_).count()});
    t0_ = t;
  }

 private:
  std::vector<StepTiming>& out_;
  std::chrono::steady_clock::time_point t0_;
};

// Keeps alive faces and the vertices they use, both in their original order, so faces far from
// any defect come out bit for bit as they went in.
CleanResult compact(const Work& w, const std::vector<uint32_t>& loaded_face, std::vector<uint32_t>& new_id) {
  CleanResult r;
  new_id.assign(w.nv(), kNoVertex);
  for (std::size_t f = 0; f < w.nf(); ++f)
    if (w.alive[f])
      for (int k = 0; k < 3; ++k) new_id[w.T[3 * f + k]] = 0;
  uint32_t n = 0;
  for (std::size_t v = 0; v < w.nv(); ++v)
    if (new_id[v] == 0) new_id[v] = n++;
    else new_id[v] = kNoVertex;
  IndexedMesh& m = r.mesh;
  m.positions.resize(3 * std::size_t(n));
  if (!w.C.empty()) m.colors.resize(4 * std::size_t(n));
  if (!w.Q.empty()) m.quality.resize(n);
  r.original_vertex.resize(n);
  for (std::size_t v = 0; v < w.nv(); ++v) {
    const uint32_t id = new_id[v];
    if (id == kNoVertex) continue;
    for (int c = 0; c < 3; ++c) m.positions[3 * std::size_t(id) + c] = w.P[3 * v + c];
    if (!w.C.empty())
      for (int c = 0; c < 4; ++c) m.colors[4 * std::size_t(id) + c] = w.C[4 * v + c];
    if (!w.Q.empty()) m.quality[id] = w.Q[v];
    r.original_vertex[id] = w.origin[v];
  }
  if (w.input_attributes) {
    m.attributes = w.input_attributes->layout();
    m.attributes.bytes.resize(std::size_t(n) * m.attributes.stride);
    for (std::size_t v = 0; v < w.nv(); ++v)
      if (new_id[v] != kNoVertex) std::copy_n(w.attributes_of(uint32_t(v)), m.attributes.stride, m.attributes.of(new_id[v]));
  }
  for (std::size_t f = 0; f < w.nf(); ++f) {
    if (!w.alive[f]) continue;
    for (int k = 0; k < 3; ++k) m.triangles.push_back(new_id[w.T[3 * f + k]]);
    m.face_flags.push_back(w.filled[f]);
    r.original_face.push_back(f < loaded_face.size() ? loaded_face[f] : kNoVertex);
    if (!w.deferred.empty()) r.face_deferred.push_back(f < w.deferred.size() ? w.deferred[f] : 0);
  }
  return r;
}

void verify(const Work& w, const std::vector<uint32_t>& new_id, CleanResult& r) {
  CleanLog& log = r.log;
  tbb::parallel_invoke([&] { log.output = diagnose_mesh(r.mesh); },
                       [&] { log.output_intersecting_pairs = find_self_intersections(r.mesh).pairs.size(); });
  // A native edge is still a boundary edge when exactly one usable face of the output has it, from
  // a to b. Only half-edges between native edges' vertices can be one of them: one pass over the
  // faces with a bit test each finds them (an edge map of the output cost a tenth of a second).
  struct Seen {
    uint32_t faces = 0, from = kNoVertex;
  };
  std::unordered_map<uint64_t, Seen> seen;
  std::vector<uint8_t> on(r.mesh.vertex_count(), 0);
  for (uint64_t k : w.native) {
    const uint32_t a = new_id[uint32_t(k >> 32)], b = new_id[uint32_t(k)];
    if (a == kNoVertex || b == kNoVertex) continue;
    seen[edge_key(a, b)];
    on[a] = on[b] = 1;
  }
  const uint32_t* T = r.mesh.triangles.data();
  for (std::size_t f = 0; f < r.mesh.face_count(); ++f) {
    const uint32_t* t = T + 3 * f;
    if (!(on[t[0]] | on[t[1]] | on[t[2]]) || has_repeated_index(t)) continue;
    for (int c = 0; c < 3; ++c) {
      const uint32_t u = t[c], v = t[(c + 1) % 3];
      if (!on[u] || !on[v]) continue;
      auto it = seen.find(edge_key(u, v));
      if (it == seen.end()) continue;
      ++it->second.faces;
      it->second.from = u;
    }
  }
  for (uint64_t k : w.native) {
    const uint32_t a = new_id[uint32_t(k >> 32)], b = new_id[uint32_t(k)];
    bool boundary = false;
    if (a != kNoVertex && b != kNoVertex) {
      const Seen& s = seen[edge_key(a, b)];
      boundary = s.faces == 1 && s.from == a;
    }
    log.native_edges_missing += !boundary;
  }
  log.open_created_edges = open_created_edges(log.output.boundary_edges, w.native.size(), log.native_edges_missing);
  log.native_edges_missing += w.native_lost;
  log.remaining = remaining_checks(log.output, log.output_intersecting_pairs, log.native_edges_missing,
                                   log.open_created_edges);
  log.success = log.remaining.empty();
}

}  // namespace

uint64_t open_created_edges(uint64_t boundary_edges, uint64_t native_edges, uint64_t native_edges_missing) {
  const uint64_t native_present = native_edges - std::min(native_edges, native_edges_missing);
  return boundary_edges - std::min(boundary_edges, native_present);
}

std::vector<std::string> remaining_checks(const MeshDiagnosis& o, uint64_t intersecting_pairs,
                                          uint64_t native_edges_missing, uint64_t open_created_edges) {
  std::vector<std::string> r;
  auto note = [&](const char* what, uint64_t n) {
    if (n) r.push_back(std::string(what) + "=" + std::to_string(n));
  };
  note("nonmanifold_edges", o.nonmanifold_edges);
  note("nonmanifold_vertices", o.nonmanifold_vertices);
  note("degenerate_faces", o.degenerate_faces);
  note("duplicate_vertices", o.duplicate_vertices);
  note("duplicate_faces", o.duplicate_faces);
  note("inconsistent_edges", o.inconsistent_edges);
  note("intersecting_pairs", intersecting_pairs);
  note("native_edges_missing", native_edges_missing);
  note("open_created_edges", open_created_edges);
  if (o.shells != 1) r.push_back("shells=" + std::to_string(o.shells));
  return r;
}

// clean_mesh on a mesh already in canonical order: the stages of docs/clean.md as one list of
// calls, with the input's checks started beside the first ones (so slightly past 120 lines).
// `attributes`: the vertex attributes of the input before renumbering, item input_of[v] for
// vertex v of `input` (null: none).
static CleanResult clean_numbered(const IndexedMesh& input, const CleanOptions& options,
                                  const PropertyBlock* attributes, const std::vector<uint32_t>* input_of) {
  CleanLog log;
  Clock clock(log.timings);
  Work w;
  if (attributes && !attributes->empty()) {
    w.input_attributes = attributes;
    w.input_of = input_of;
    w.made = attributes->layout();
  }
  // The input's checks (diagnosis and the full intersection search) read only the input, and
  // nothing before the loop needs them: they run beside stages 1-4, which are mostly serial.
  // Faces with out-of-range indices cannot be diagnosed; they are counted by the weld stage.
  const std::size_t nv = input.vertex_count();
  auto in_range = [&](std::size_t f) {
    const uint32_t* t = &input.triangles[3 * f];
    return t[0] < nv && t[1] < nv && t[2] < nv;
  };
  std::size_t bad = 0;
  for (std::size_t f = 0; f < input.face_count(); ++f) bad += !in_range(f);
  IndexedMesh valid_copy;
  if (bad) {
    valid_copy.positions = input.positions;
    for (std::size_t f = 0; f < input.face_count(); ++f)
      if (in_range(f)) valid_copy.triangles.insert(valid_copy.triangles.end(), &input.triangles[3 * f], &input.triangles[3 * f] + 3);
  }
  const IndexedMesh& valid = bad ? valid_copy : input;
  // Only the loop's first intersection step needs the input's pairs; the diagnosis is only
  // reported, so it runs beside the loop.
  MeshDiagnosis input_diagnosis;
  std::vector<std::pair<uint32_t, uint32_t>> input_pairs;
  double diagnosis_seconds = 0, pairs_seconds = 0, waited_seconds = 0;
  auto timed = [](double& seconds, auto&& body) {
    const auto t0 = std::chrono::steady_clock::now();
    body();
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  tbb::task_group pairs_task, diagnosis_task;
  pairs_task.run([&] {
    timed(pairs_seconds, [&] {
      if (options.input_pairs) {
        input_pairs = *options.input_pairs;
        return;
      }
      const uint64_t cap = intersection_candidate_cap(valid.face_count());
      SelfIntersectionResult si = find_self_intersections(valid, cap);
      if (!si.complete) throw FaceSoupError(valid.face_count(), cap);
      input_pairs = std::move(si.pairs);
    });
  });
  w.float_positions = !input.double_precision;
  try {
    EdgeMap stage_edges;  // stage 1 builds it for stage 2; stage 4 builds another for the loop
    load_and_weld(input, w, log, &stage_edges);
    if (options.frozen_faces) {
      // Stage 1 keeps the input's face order when every index is in range (a cluster's always are).
      if (w.nf() != input.face_count()) throw std::invalid_argument("clean_mesh: frozen faces need in-range indices");
      w.frozen = *options.frozen_faces;
    }
    w.keep_all = options.keep_all_components;
    w.defer_blocked = options.defer_blocked_defects;
    clock.lap("load and weld");
    repair_topology(w, log, &stage_edges);
    stage_edges.clear();
    clock.lap("topology");
    select_component(w, options, log);
    resolve_pinches(w, log);
    clock.lap("components");
    tag_native_boundaries(w, log, &stage_edges);
    clock.lap("tag native boundaries");
    w.await_input_pairs = [&] {
      timed(waited_seconds, [&] { pairs_task.wait(); });
      w.input_pairs = std::move(input_pairs);
      w.have_input_pairs = true;
      // The diagnosis starts now: until here the search (two threads) and stages 1-4 (one) fill
      // both cores, and the loop is mostly serial.
      if (options.verify)
        diagnosis_task.run([&] { timed(diagnosis_seconds, [&] { input_diagnosis = diagnose_mesh(valid); }); });
    };
    run_clean_loop(w, options, log, &stage_edges);
    stage_edges.clear();
    if (!w.have_input_pairs) w.await_input_pairs();  // the loop ran no iteration
    clock.lap("clean loop");
  } catch (...) {
    try {  // they reference this frame
      pairs_task.wait();
    } catch (...) {
    }
    try {
      diagnosis_task.wait();
    } catch (...) {
    }
    throw;
  }
  log.timings.push_back({"  of which waiting for the input's intersections", waited_seconds});
  log.input_intersecting_pairs = w.input_pairs.size();
  log.timings.insert(log.timings.begin(), StepTiming{"input intersections (beside stages 1-4)", pairs_seconds});
  std::vector<uint32_t> new_id;
  // Stage 1 loads the in-range faces in input order: work face f is the f-th of them.
  std::vector<uint32_t> loaded_face;
  loaded_face.reserve(input.face_count());
  for (std::size_t f = 0; f < input.face_count(); ++f)
    if (in_range(f)) loaded_face.push_back(static_cast<uint32_t>(f));
  CleanResult r = compact(w, loaded_face, new_id);
  for (uint64_t k : w.native) {
    const uint32_t a = new_id[uint32_t(k >> 32)], b = new_id[uint32_t(k)];
    if (a == kNoVertex || b == kNoVertex) continue;
    r.native_edges.push_back({a, b});
    if (w.pinch_exposed.count(directed_key(w.base[uint32_t(k >> 32)], w.base[uint32_t(k)]))) r.native_exposed.push_back({a, b});
  }
  std::sort(r.native_edges.begin(), r.native_edges.end());
  std::sort(r.native_exposed.begin(), r.native_exposed.end());
  for (uint32_t f : w.pinch_removed)
    if (f < loaded_face.size()) r.pinch_removed_faces.push_back(loaded_face[f]);
  r.mesh.double_precision = input.double_precision;
  log.unreferenced_vertices_dropped = w.nv() - r.mesh.vertex_count();
  clock.lap("compact");
  diagnosis_task.wait();
  clock.lap("waiting for the input's diagnosis");
  log.input = std::move(input_diagnosis);
  log.timings.insert(log.timings.begin() + 1, StepTiming{"diagnose input (beside the loop)", diagnosis_seconds});
  r.log = std::move(log);
  if (!options.verify) return r;
  const auto t0 = std::chrono::steady_clock::now();
  verify(w, new_id, r);
  r.log.timings.push_back({"verify", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
  return r;
}

namespace {

// The permutation that sorts `key` (kNoVertex last), equal keys by position.
std::vector<uint32_t> order_by(const std::vector<uint32_t>& key) {
  std::vector<uint32_t> order(key.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<uint32_t>(i);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
  return order;
}

template <class T>
void permute(std::vector<T>& a, const std::vector<uint32_t>& order, std::size_t width) {
  if (a.empty()) return;
  std::vector<T> b(a.size());
  for (std::size_t i = 0; i < order.size(); ++i) std::copy_n(&a[width * order[i]], width, &b[width * i]);
  a.swap(b);
}

// Puts a result cleaned in canonical order back in the input's order: kept vertices and faces
// by their input index, those cleaning made after them in their (canonical) order. A clean input
// then comes out as it went in, and vertex copies split at one input vertex stay in the order
// the canonical numbering gave them.
void restore_input_order(CleanResult& r) {
  const std::vector<uint32_t> vo = order_by(r.original_vertex);
  std::vector<uint32_t> at(vo.size());
  for (std::size_t i = 0; i < vo.size(); ++i) at[vo[i]] = static_cast<uint32_t>(i);
  IndexedMesh& m = r.mesh;
  permute(m.positions, vo, 3);
  permute(m.colors, vo, 4);
  permute(m.quality, vo, 1);
  permute(m.attributes.bytes, vo, m.attributes.stride);
  permute(r.original_vertex, vo, 1);
  for (uint32_t& v : m.triangles) v = at[v];
  for (auto* edges : {&r.native_edges, &r.native_exposed})
    for (auto& [a, b] : *edges) a = at[a], b = at[b];
  std::sort(r.native_exposed.begin(), r.native_exposed.end());
  const std::vector<uint32_t> fo = order_by(r.original_face);
  permute(m.triangles, fo, 3);
  permute(m.face_flags, fo, 1);
  permute(r.original_face, fo, 1);
  permute(r.face_deferred, fo, 1);
}

}  // namespace

// The input is renumbered canonically first (spatial_order.hpp) and the result put back in the
// input's order at the end: every stage walks the surface in space order whatever order the
// file has (a shuffled copy of a 4.4M-face scan cleaned 3.6x slower), and two files listing one
// surface in different orders clean to the same mesh up to that numbering.
CleanResult clean_mesh(const IndexedMesh& input, const CleanOptions& options) {
  IndexedMesh mesh;
  const CanonicalMesh c = canonical_order(input, mesh);
  CleanOptions o = options;
  std::vector<uint8_t> frozen;
  if (options.frozen_faces) {
    frozen.resize(c.face_order.size());
    for (std::size_t i = 0; i < frozen.size(); ++i) frozen[i] = (*options.frozen_faces)[c.face_order[i]];
    o.frozen_faces = &frozen;
  }
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  if (options.input_pairs) {
    std::vector<uint32_t> at(c.face_order.size());
    for (std::size_t i = 0; i < at.size(); ++i) at[c.face_order[i]] = static_cast<uint32_t>(i);
    pairs.reserve(options.input_pairs->size());
    for (const auto& [a, b] : *options.input_pairs) pairs.emplace_back(std::minmax(at[a], at[b]));
    std::sort(pairs.begin(), pairs.end());
    o.input_pairs = &pairs;
  }
  CleanResult r = clean_numbered(mesh, o, &input.attributes, &c.vertex_order);
  for (uint32_t& v : r.original_vertex)
    if (v != kNoVertex) v = c.vertex_order[v];
  for (std::size_t f = 0; f < r.original_face.size(); ++f) {
    uint32_t& from = r.original_face[f];
    if (from == kNoVertex) continue;
    // The input's first corner first again.
    const int m = c.face_rotation[from];
    uint32_t* t = &r.mesh.triangles[3 * f];
    const uint32_t k[3] = {t[0], t[1], t[2]};
    for (int j = 0; j < 3; ++j) t[j] = k[(j + 3 - m) % 3];
    from = c.face_order[from];
  }
  for (uint32_t& f : r.pinch_removed_faces) f = c.face_order[f];
  std::sort(r.pinch_removed_faces.begin(), r.pinch_removed_faces.end());
  if (!options.keep_canonical_order) restore_input_order(r);
  if (!input.face_attributes.empty()) {
    // A face that comes from an input face keeps its values; one cleaning made (filled) gets 0s.
    PropertyBlock& fa = r.mesh.face_attributes;
    fa = input.face_attributes.layout();
    fa.bytes.assign(r.mesh.face_count() * fa.stride, 0);
    for (std::size_t f = 0; f < r.mesh.face_count(); ++f)
      if (r.original_face[f] != kNoVertex) std::copy_n(input.face_attributes.of(r.original_face[f]), fa.stride, fa.of(f));
  }
  if (!r.mesh.attributes.empty()) {
    // A made vertex's normal is the surface's there, not its loop's blend.
    std::vector<uint8_t> made(r.mesh.vertex_count(), 0);
    for (std::size_t v = 0; v < made.size(); ++v) made[v] = r.original_vertex[v] == kNoVertex;
    recompute_normals(r.mesh, &made);
  }
  return r;
}

}  // namespace gravifix
