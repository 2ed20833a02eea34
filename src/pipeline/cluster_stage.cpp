#include "cluster_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <atomic>
#include <mutex>
#include <optional>
#include <unordered_set>

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include "face_attribute_table.hpp"
#include "id_rank.hpp"
#include "locked_fans.hpp"
#include "simplify/guarded_simplify.hpp"
#include "mesh/edge_map.hpp"
#include "mesh/self_intersections.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "simplify/qem_simplify.hpp"
#include "core/errors.hpp"
#include "core/memory.hpp"
#include "proven_faces.hpp"
#include "verify_output.hpp"

namespace gravifix {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Whether a vertex of the local mesh has a NaN or Inf coordinate.
bool has_nonfinite_vertex(const LocalMesh& L) {
  for (double x : L.mesh.positions)
    if (!std::isfinite(x)) return true;
  return false;
}

// Whether the clean loop may have left a created hole open: it undid a fill, or its last
// iteration removed faces (it ran out of iterations). Otherwise every hole it opened was filled.
bool loop_may_have_left_holes(const CleanLog& log) {
  for (const CleanIteration& it : log.iterations)
    if (it.faces_undone) return true;
  return !log.iterations.empty() && log.iterations.back().faces_removed > 0;
}

// Whether the clean loop converged: its last iteration found nothing it could change (every pair,
// fold or degenerate face left touches a frozen or deferred face, which go to the band) and undid
// no fill. Then no two faces of the result that stay in the cluster's interior meet.
bool loop_converged(const CleanLog& log) {
  if (log.iterations.empty()) return false;
  const CleanIteration& last = log.iterations.back();
  return last.faces_removed == 0 && last.holes_filled == 0 && last.faces_undone == 0;
}

// The input faces (local ids) around the created holes a cluster's clean left open: the input
// faces it removed that connect through vertices to an open edge (a boundary edge of the result
// that is not native), with two more vertex rings of input faces. Empty when no hole is open.
std::vector<uint32_t> faces_at_open_holes(const IndexedMesh& input, const CleanResult& r) {
  std::vector<uint64_t> native;
  for (auto [a, b] : r.native_edges) native.push_back(edge_key(a, b));
  std::sort(native.begin(), native.end());
  EdgeMap em;
  em.build(r.mesh.triangles);
  std::vector<uint32_t> seeds;  // input vertices on an open edge
  em.for_each_edge([&](std::size_t i, std::size_t j) {
    if (j - i != 1 || std::binary_search(native.begin(), native.end(), uint64_t{em.entries()[i].key})) return;
    const uint32_t h = em.entries()[i].he;
    for (uint32_t u : {r.mesh.triangles[h], r.mesh.triangles[next_corner(h)]})
      if (r.original_vertex[u] != kNoVertex) seeds.push_back(r.original_vertex[u]);
  });
  if (seeds.empty()) return {};
  const std::size_t nv = input.vertex_count(), nf = input.face_count();
  std::vector<uint32_t> offset(nv + 1, 0), at(3 * nf);
  for (uint32_t v : input.triangles) ++offset[v + 1];
  for (std::size_t v = 0; v < nv; ++v) offset[v + 1] += offset[v];
  {
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (std::size_t h = 0; h < 3 * nf; ++h) at[fill[input.triangles[h]]++] = static_cast<uint32_t>(h / 3);
  }
  std::vector<uint8_t> kept(nf, 0), taken(nf, 0), reached(nv, 0);
  for (uint32_t o : r.original_face)
    if (o != kNoVertex) kept[o] = 1;
  std::vector<uint32_t> out;
  auto reach = [&](uint32_t v, bool removed_only, std::vector<uint32_t>& next) {
    for (uint32_t x = offset[v]; x < offset[v + 1]; ++x) {
      const uint32_t f = at[x];
      if (taken[f] || (removed_only && kept[f])) continue;
      taken[f] = 1;
      out.push_back(f);
      for (int k = 0; k < 3; ++k) {
        const uint32_t w = input.triangles[3 * std::size_t(f) + k];
        if (!reached[w]) reached[w] = 1, next.push_back(w);
      }
    }
  };
  // The removed faces connected to the open edges, then two rings of any input face.
  for (uint32_t v : seeds) reached[v] = 1;
  std::vector<uint32_t> ring = seeds, all;
  while (!ring.empty()) {
    all.insert(all.end(), ring.begin(), ring.end());
    std::vector<uint32_t> next;
    for (uint32_t v : ring) reach(v, true, next);
    ring.swap(next);
  }
  for (int k = 0; k < 2; ++k) {
    std::vector<uint32_t> next;
    for (uint32_t v : all) reach(v, false, next);
    all.swap(next);
  }
  return out;
}

}  // namespace

namespace {

// One cluster's work, step by step in the order process_cluster runs them; each step leaves what
// the next one reads as a member, and the large arrays go as soon as no later step needs them
// (two clusters are in flight, and the pre-simplification is the largest allocation).
class ClusterWork {
 public:
  ClusterWork(const MappedPly& mesh, const Partition& part, uint32_t c, const ClusterPlan& plan, const ClusterStores& out)
      : mesh_(mesh), part_(part), c_(c), plan_(plan), out_(out) {
    s_.cluster = c;
  }
  ClusterSummary run();

 private:
  void load();
  void freeze();
  void diagnose_input();
  void hand_nonfinite_faces();
  void clean();
  void write_created_and_natives();
  void split_band_and_interior();
  void prove_interior();
  void add_guard_context(const std::vector<uint32_t>& to_interior_before);
  void drop_guard_context();
  std::optional<std::vector<uint32_t>> manifold_copies();
  void pre_simplify();
  bool to_band(std::size_t f) const {
    const uint32_t o = r_.original_face[f];
    return (o != kNoVertex && frozen_[o]) || (!r_.face_deferred.empty() && r_.face_deferred[f]);
  }
  uint64_t append_pre(const IndexedMesh& m, const std::vector<uint32_t>* original_index,
                      const std::vector<uint8_t>& context);

  const MappedPly& mesh_;
  const Partition& part_;
  const uint32_t c_;
  const ClusterPlan& plan_;
  const ClusterStores& out_;
  ClusterSummary s_;
  std::vector<char> bytes_;       // the cluster's records, until the NaN faces are handed over
  LocalMesh L_;
  std::vector<uint8_t> frozen_;   // per local face
  std::vector<uint8_t> cv_;       // counted vertices (per local vertex)
  std::vector<std::pair<uint32_t, uint32_t>> pairs_;  // the input's intersecting pairs
  std::unordered_set<uint64_t> handed_edges_;   // of faces handed over: their edges are not native
  std::unordered_set<uint32_t> handed_corners_;  // their finite corners (global ids): band rim
  CleanResult r_;
  std::vector<uint32_t> gid_;     // per result vertex: global id or OutFace::kNewVertex | k
  std::vector<NewVertex> created_;
  IndexedMesh interior_;           // the interior, then the guard's context (add_guard_context)
  std::vector<uint32_t> interior_gid_;  // per interior (and context) vertex
  std::vector<uint8_t> locked_;   // per interior vertex: shared with the band; every context vertex
  std::size_t interior_vertices_ = 0, interior_face_count_ = 0;  // before the context
  std::vector<OutFace> full_;     // the interior at full resolution
  std::vector<uint32_t> full_source_;  // per full_ face, when the stores take sources
};

void ClusterWork::load() {
  const auto t0 = Clock::now();
  bytes_ = part_.chunks->read(c_);
  L_ = local_mesh(mesh_, reinterpret_cast<const FaceRecord*>(bytes_.data()), bytes_.size() / sizeof(FaceRecord));
  for (uint8_t g : L_.ghost) s_.ghost_faces += g;
  s_.owned_faces = L_.global_face.size() - s_.ghost_faces;
  s_.seconds_load = since(t0);
}

// Frozen: ghosts, and own faces within two rings of a vertex another cluster's faces use.
void ClusterWork::freeze() {
  const std::size_t nv = L_.global_vertex.size(), nf = L_.global_face.size();
  std::vector<uint8_t> shared(nv, 0), near(nv, 0);
  frozen_.assign(nf, 0);
  for (std::size_t v = 0; v < nv; ++v) shared[v] = part_.shared[L_.global_vertex[v]];
  const uint32_t* T = L_.mesh.triangles.data();
  for (std::size_t f = 0; f < nf; ++f)
    if (shared[T[3 * f]] || shared[T[3 * f + 1]] || shared[T[3 * f + 2]])
      near[T[3 * f]] = near[T[3 * f + 1]] = near[T[3 * f + 2]] = 1;
  for (std::size_t f = 0; f < nf; ++f) {
    frozen_[f] = L_.ghost[f] || near[T[3 * f]] || near[T[3 * f + 1]] || near[T[3 * f + 2]];
    s_.frozen_faces += frozen_[f] && !L_.ghost[f];
  }
}

// The input's diagnosis, each element counted in one cluster only.
void ClusterWork::diagnose_input() {
  const auto t0 = Clock::now();
  const std::size_t nf = L_.global_face.size();
  cv_ = counted_vertices(L_);
  std::vector<uint8_t> cf(nf);
  for (std::size_t f = 0; f < nf; ++f) cf[f] = !L_.ghost[f];
  DiagnoseScope scope;
  scope.counted_vertex = &cv_;
  scope.counted_face = &cf;
  scope.boundary_edges = &s_.input_boundary;
  scope.duplicate_vertices = false;  // sum_clusters takes the partition's welds
  // Capped as clean's own search is: a cluster of a triangle soup would cost time quadratic in
  // its faces, and the run is refused as `clean` refuses the file.
  const uint64_t cap = intersection_candidate_cap(L_.mesh.face_count());
  SelfIntersectionResult found;
  // Side by side: both only read the mesh, and each has serial passes the other's threads fill.
  tbb::parallel_invoke([&] { s_.input = diagnose_mesh(L_.mesh, nullptr, &scope); },
                       [&] { found = find_self_intersections(L_.mesh, cap); });
  for (auto& [a, b] : s_.input_boundary) a = L_.global_vertex[a], b = L_.global_vertex[b];
  if (!found.complete) throw FaceSoupError(L_.mesh.face_count(), cap, "the cluster's");
  pairs_ = std::move(found.pairs);
  s_.input_intersecting_pairs = counted_pairs(L_, pairs_);
  s_.seconds_diagnose = since(t0);
}

// A face at a NaN/Inf vertex is removed by every clean that holds it, and the hole refilled: on
// the border (frozen, or a ghost) two clusters would both do it. Every such face goes to the band
// as it is (once, from its owner), and the cluster goes on without it: the faces around one NaN
// vertex are placed by their finite corners and can fall into different clusters, and a hole is
// only closed by a pass that removed all of them (one that removed some left an outline through
// the NaN vertex, which no patch can use: an open 3-edge hole).
void ClusterWork::hand_nonfinite_faces() {
  if (plan_.single || !has_nonfinite_vertex(L_)) return;
  const FaceRecord* rec = reinterpret_cast<const FaceRecord*>(bytes_.data());
  const std::size_t nf = L_.global_face.size();
  auto finite_corner = [&](std::size_t f, int k) {
    const double* p = &L_.mesh.positions[3 * std::size_t(L_.mesh.triangles[3 * f + k])];
    return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
  };
  std::vector<FaceRecord> keep;
  std::vector<uint8_t> keep_frozen;
  bool removed = false;
  for (std::size_t f = 0; f < nf; ++f) {
    if (finite_corner(f, 0) && finite_corner(f, 1) && finite_corner(f, 2)) {
      keep.push_back(rec[f]);
      keep_frozen.push_back(frozen_[f]);
      continue;
    }
    if (!L_.ghost[f]) out_.band->append(c_, &rec[f], sizeof rec[f]), ++s_.band_faces;
    for (int k = 0; k < 3; ++k) {
      handed_edges_.insert(edge_key(rec[f].v[k], rec[f].v[(k + 1) % 3]));
      if (finite_corner(f, k)) handed_corners_.insert(rec[f].v[k]);
    }
    removed = true;
  }
  if (!removed) return;
  L_ = local_mesh(mesh_, keep.data(), keep.size());
  frozen_.swap(keep_frozen);
  pairs_ = find_self_intersections(L_.mesh).pairs;
  cv_ = counted_vertices(L_);  // the native-edge rule indexes the new local mesh
}

void ClusterWork::clean() {
  const auto t0 = Clock::now();
  CleanOptions co;
  co.max_iterations = plan_.max_iterations;
  co.input_pairs = &pairs_;
  co.verify = false;
  co.keep_canonical_order = true;  // the clean file's cells in space order (CleanOptions)
  if (!plan_.single) {
    co.frozen_faces = &frozen_;
    co.keep_all_components = true;
    co.defer_blocked_defects = true;
  }
  r_ = clean_mesh(L_.mesh, co);
  // A created hole the loop left open (it undid a fill whose patches met the surface in more
  // pairs than the defects they replaced: its frozen border kept it from removing more) can be
  // closed by no later pass: its faces are interior, and the band would see only the part of its
  // outline at its rim, and fill that (a patch over a partial outline, which met itself and was
  // refilled the same way every iteration). Its input faces go to the band as they were, with
  // two rings: the cluster is cleaned again with them frozen. (A second try for a hole that
  // opens elsewhere then.)
  for (int round = 0; round < 2 && !plan_.single && loop_may_have_left_holes(r_.log); ++round) {
    const std::vector<uint32_t> hand = faces_at_open_holes(L_.mesh, r_);
    if (hand.empty()) break;
    for (uint32_t f : hand) frozen_[f] = 1;
    s_.handed_open_hole_faces += hand.size();
    r_ = clean_mesh(L_.mesh, co);
  }
  s_.clean = r_.log;
  std::vector<std::pair<uint32_t, uint32_t>>().swap(pairs_);
  s_.seconds_clean = since(t0);
}

// The vertices the clean made, and the native edges this cluster counts (its counted-vertex rule
// on the lower end).
void ClusterWork::write_created_and_natives() {
  PropertyBlock created_attributes = r_.mesh.attributes.layout();
  gid_ = result_vertex_ids(r_, L_.global_vertex, created_, &created_attributes);
  s_.created_vertices = created_.size();
  if (!created_.empty()) out_.created->append(c_, created_.data(), created_.size() * sizeof(NewVertex));
  if (!created_attributes.bytes.empty())
    out_.created_attributes->append(c_, created_attributes.bytes.data(), created_attributes.bytes.size());
  std::vector<uint32_t> pairs_out;
  for (auto [a, b] : r_.native_edges) {
    const uint32_t oa = r_.original_vertex[a], ob = r_.original_vertex[b];
    if (oa == kNoVertex || ob == kNoVertex) continue;
    const uint32_t lower = L_.global_vertex[oa] < L_.global_vertex[ob] ? oa : ob;
    if (!cv_[lower]) continue;
    if (!handed_edges_.empty() && handed_edges_.count(edge_key(L_.global_vertex[oa], L_.global_vertex[ob]))) continue;
    pairs_out.push_back(gid_[a]);
    pairs_out.push_back(gid_[b]);
  }
  if (!pairs_out.empty()) out_.native->append(c_, pairs_out.data(), pairs_out.size() * sizeof(uint32_t));
}

// The result split into band faces (frozen, unchanged; deferred) and the interior, written at full
// resolution; the interior's vertices on the band's rim are locked.
void ClusterWork::split_band_and_interior() {
  const std::size_t rv = r_.mesh.vertex_count(), rf = r_.mesh.face_count();
  const IndexedMesh& m = r_.mesh;
  std::vector<uint32_t> to_interior(rv, kNoVertex);
  std::vector<uint8_t> in_band(rv, 0);
  for (std::size_t f = 0; f < rf; ++f) {
    const uint32_t o = r_.original_face[f];
    if (!to_band(f) || (o != kNoVertex && L_.ghost[o])) continue;
    // A made face's record names no input face (the band reads the index as its source).
    FaceRecord rec{o != kNoVertex ? L_.global_face[o] : kMadeBandFace, {gid_[m.triangles[3 * f]], gid_[m.triangles[3 * f + 1]], gid_[m.triangles[3 * f + 2]]}};
    out_.band->append(c_, &rec, sizeof rec);
    for (int k = 0; k < 3; ++k) in_band[m.triangles[3 * f + k]] = 1;
    ++s_.band_faces;
  }
  // The corners of handed faces are on the band's rim: the faces around them go to the band as
  // ghosts (the hole the band opens is closed against them) and they stay out of pre-simplification.
  if (!handed_corners_.empty())
    for (std::size_t u = 0; u < rv; ++u)
      if (!(gid_[u] & OutFace::kNewVertex) && handed_corners_.count(gid_[u])) in_band[u] = 1;
  for (std::size_t f = 0; f < rf; ++f) {
    if (to_band(f)) continue;
    OutFace of{};
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = m.triangles[3 * f + k];
      of.v[k] = gid_[u];
      if (to_interior[u] == kNoVertex) {
        to_interior[u] = static_cast<uint32_t>(interior_gid_.size());
        interior_gid_.push_back(gid_[u]);
        interior_.positions.insert(interior_.positions.end(), &m.positions[3 * u], &m.positions[3 * u] + 3);
        if (m.has_colors()) interior_.colors.insert(interior_.colors.end(), &m.colors[4 * u], &m.colors[4 * u] + 4);
        if (!m.quality.empty()) interior_.quality.push_back(m.quality[u]);
      }
      interior_.triangles.push_back(to_interior[u]);
    }
    of.filled = m.face_flags.empty() ? 0 : m.face_flags[f];
    interior_.face_flags.push_back(static_cast<uint8_t>(of.filled));
    full_.push_back(of);
    if (out_.full_source) {
      const uint32_t o = r_.original_face[f];
      full_source_.push_back(o != kNoVertex ? L_.global_face[o] : kNoSourceFace);
    }
  }
  s_.interior_faces = full_.size();
  if (!full_.empty()) out_.full->append(c_, full_.data(), full_.size() * sizeof(OutFace));
  if (!full_source_.empty()) {
    out_.full_source->append(c_, full_source_.data(), full_source_.size() * sizeof(uint32_t));
    // Each interior face tagged with its source + 1: a level of it keeps the tag of a face whose
    // corners are its own, and 0 (none) for a face a collapse re-pointed (SimplifyLevel).
    PropertyBlock& tag = interior_.face_attributes;
    tag.add("source", PlyScalar::uint32);
    tag.bytes.resize(full_source_.size() * sizeof(uint32_t));
    for (std::size_t f = 0; f < full_source_.size(); ++f) {
      const uint32_t t = full_source_[f] + 1;  // kNoSourceFace + 1 == 0
      std::memcpy(tag.of(f), &t, sizeof t);
    }
  }
  prove_interior();
  locked_.assign(interior_gid_.size(), 0);
  std::vector<uint32_t> rim;
  for (std::size_t u = 0; u < rv; ++u)
    if (in_band[u] && to_interior[u] != kNoVertex) {
      locked_[to_interior[u]] = 1;
      rim.push_back(gid_[u]);
    }
  s_.rim_vertices = rim.size();
  if (!rim.empty()) out_.rim->append(c_, rim.data(), rim.size() * sizeof(uint32_t));
  add_guard_context(to_interior);
}

// The cluster's other faces (its band faces, the ghosts) after the interior's, every vertex of
// theirs locked: the pre-simplification's guard then sees what lies around the interior. Without
// them a collapse near the rim could cut through a band face or a ghost, and that crossing went
// into the stitched mesh, where no later pass can undo it (the 71M-face bunny refinement's stitched
// mesh had 9, and its 1M level needed a repair). A context face has a corner off the interior
// (so it is told apart from the interior's faces in the result) and none at a free vertex (so
// no collapse changes it); faces with a repeated corner are left out.
void ClusterWork::add_guard_context(const std::vector<uint32_t>& to_interior_before) {
  const IndexedMesh& m = r_.mesh;
  interior_vertices_ = interior_gid_.size();
  interior_face_count_ = interior_.face_count();
  std::vector<uint32_t> to = to_interior_before;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    if (!to_band(f)) continue;
    const uint32_t* t = &m.triangles[3 * f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    bool off_interior = false, at_free = false;
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = to[t[k]];
      off_interior |= i == kNoVertex || i >= interior_vertices_;
      at_free |= i != kNoVertex && i < interior_vertices_ && !locked_[i];
    }
    if (!off_interior || at_free) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = t[k];
      if (to[u] == kNoVertex) {
        to[u] = static_cast<uint32_t>(interior_gid_.size());
        interior_gid_.push_back(gid_[u]);
        interior_.positions.insert(interior_.positions.end(), &m.positions[3 * u], &m.positions[3 * u] + 3);
        if (m.has_colors()) interior_.colors.insert(interior_.colors.end(), &m.colors[4 * u], &m.colors[4 * u] + 4);
        if (!m.quality.empty()) interior_.quality.push_back(m.quality[u]);
        locked_.push_back(1);
      }
      interior_.triangles.push_back(to[u]);
    }
    interior_.face_flags.push_back(0);
    if (!interior_.face_attributes.empty())  // no source: dropped from the output anyway
      interior_.face_attributes.bytes.resize(interior_.face_attributes.bytes.size() + interior_.face_attributes.stride, 0);
  }
}

// Back to the interior alone (a context that is not a manifold where the interior is one).
void ClusterWork::drop_guard_context() {
  const std::size_t nv = interior_vertices_, nf = interior_face_count_;
  interior_.positions.resize(3 * nv);
  if (interior_.has_colors()) interior_.colors.resize(4 * nv);
  if (!interior_.quality.empty()) interior_.quality.resize(nv);
  interior_.triangles.resize(3 * nf);
  interior_.face_flags.resize(nf);
  if (!interior_.face_attributes.empty()) interior_.face_attributes.bytes.resize(nf * interior_.face_attributes.stride);
  interior_gid_.resize(nv);
  locked_.resize(nv);
}

// The copies that make interior_ a manifold for QEM (locked_fans.hpp), or none when it cannot be.
std::optional<std::vector<uint32_t>> ClusterWork::manifold_copies() {
  return manifold_with_locked_copies(interior_, locked_);
}

// The interior's input faces are proved free of intersections when the loop converged: with each
// other by the loop's last search, and with every face of another cluster's interior that is an
// input face too, because such a face that could meet one of them overlaps this cell's reach and
// was here as a ghost (docs/run.md, stage 6). Filled faces are not: a patch may reach a patch
// of the next cluster, which neither saw.
void ClusterWork::prove_interior() {
  if (!loop_converged(r_.log)) return;
  const double* P = interior_.positions.data();
  const uint32_t* T = interior_.triangles.data();
  for (std::size_t f = 0; f < full_.size(); ++f) {
    if (full_[f].filled) continue;
    ++s_.proven_faces;
    s_.proven_hash += face_geometry_hash(&P[3 * std::size_t(T[3 * f])], &P[3 * std::size_t(T[3 * f + 1])],
                                         &P[3 * std::size_t(T[3 * f + 2])]);
  }
}

// The interior's faces in global ids as the pre-simplified output: `m` is the interior itself
// (no `original_index`) or a level of it; faces at a context vertex (`context`, per vertex of
// interior_) are the guard's context, not output. Returns the faces written.
uint64_t ClusterWork::append_pre(const IndexedMesh& m, const std::vector<uint32_t>* original_index,
                                 const std::vector<uint8_t>& context) {
  std::vector<OutFace> pre;
  std::vector<uint32_t> source;  // per written face, with face attributes: its source (the tag - 1)
  const bool sources = out_.pre_source && !m.face_attributes.empty();
  pre.reserve(m.face_count());
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    OutFace of{};
    bool at_context = false;
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = m.triangles[3 * f + k];
      const uint32_t i = original_index ? (*original_index)[u] : u;
      at_context |= context[i] != 0;
      of.v[k] = interior_gid_[i];
    }
    if (at_context) continue;
    of.filled = m.face_flags.empty() ? 0 : m.face_flags[f];
    pre.push_back(of);
    if (sources) {
      uint32_t t;
      std::memcpy(&t, m.face_attributes.of(f), sizeof t);
      source.push_back(t - 1);  // the tag is source + 1
    }
  }
  if (!pre.empty()) out_.pre->append(c_, pre.data(), pre.size() * sizeof(OutFace));
  if (!source.empty()) out_.pre_source->append(c_, source.data(), source.size() * sizeof(uint32_t));
  return pre.size();
}

// Pre-simplification of the interior, the shared vertices locked, to the plan's ratio, guarded
// with the cluster's other faces around it as a fixed context.
void ClusterWork::pre_simplify() {
  const auto t0 = Clock::now();
  const std::size_t nv = interior_vertices_;
  s_.pre_vertices_in = s_.pre_vertices_out = nv;
  const uint64_t target = std::max<uint64_t>(s_.rim_vertices + 4, static_cast<uint64_t>(plan_.keep_ratio * double(nv)));
  const bool simplify = plan_.keep_ratio < 1.0 && target < nv;
  if (!simplify && !full_.empty()) out_.pre->append(c_, full_.data(), full_.size() * sizeof(OutFace));
  if (!simplify && !full_source_.empty())
    out_.pre_source->append(c_, full_source_.data(), full_source_.size() * sizeof(uint32_t));
  std::vector<OutFace>().swap(full_);
  std::vector<uint32_t>().swap(full_source_);
  bool simplified = false;
  std::vector<uint8_t> context;
  if (simplify) {
    std::optional<std::vector<uint32_t>> copies = manifold_copies();
    if (!copies && interior_.face_count() > interior_face_count_) {
      drop_guard_context();
      copies = manifold_copies();
    }
    const std::size_t before_copies = interior_.vertex_count() - (copies ? copies->size() : 0);
    context.assign(before_copies, 1);
    std::fill(context.begin(), context.begin() + static_cast<std::ptrdiff_t>(nv), 0);
    if (!copies) {
      s_.pre_skipped_not_manifold = true;  // QEM needs a manifold; the global pass gets it as is
    } else {
      for (uint32_t v : *copies) {
        interior_gid_.push_back(interior_gid_[v]);
        context.push_back(context[v]);
      }
      s_.pre_rim_vertex_copies = copies->size();
      s_.pre_context_faces = interior_.face_count() - interior_face_count_;
      SimplifyOptions so;
      so.targets = {target + (interior_.vertex_count() - nv)};  // the context and the copies are locked
      so.locked = &locked_;
      SimplifyResult sr = simplify_guarded(interior_, so);  // guarded where collapses would cross
      s_.pre_guarded_faces = sr.guarded_faces;
      s_.pre_guard_rejections = sr.rejections.intersection;
      if (!sr.levels.empty()) {
        const SimplifyLevel& lv = sr.levels.front();
        s_.pre_faces = append_pre(lv.mesh, &lv.original_index, context);
        uint64_t kept = 0;
        for (uint32_t i : lv.original_index) kept += context[i] == 0;
        s_.pre_vertices_out = kept;
        simplified = true;
      }
    }
  }
  if (!simplified) {
    s_.pre_faces = s_.interior_faces;
    if (simplify) append_pre(interior_, nullptr, context);  // not done after all: the interior as it is
  }
  s_.seconds_simplify = since(t0);
}

ClusterSummary ClusterWork::run() {
  load();
  if (L_.global_face.empty()) return s_;
  freeze();
  diagnose_input();
  hand_nonfinite_faces();
  std::vector<char>().swap(bytes_);
  clean();
  write_created_and_natives();
  split_band_and_interior();
  // What the clean needed goes before the QEM pass, the cluster's largest allocation.
  r_ = CleanResult();
  L_ = LocalMesh();
  for (auto* a : {&frozen_, &cv_}) std::vector<uint8_t>().swap(*a);
  std::vector<uint32_t>().swap(gid_);
  std::vector<NewVertex>().swap(created_);
  handed_edges_ = {};
  pre_simplify();
  return s_;
}

}  // namespace

ClusterSummary process_cluster(const MappedPly& mesh, const Partition& part, uint32_t c, const ClusterPlan& plan,
                               const ClusterStores& out) {
  return ClusterWork(mesh, part, c, plan, out).run();
}

namespace {

// The scan's clean log from the clusters' and the partition's: the input's diagnosis (each element
// counted once; shells and loops joined globally), what the clusters changed, and the components
// (a single cluster's clean saw them whole; a split scan's partition joined and selected them).
CleanLog sum_clusters(uint64_t nv, const PartitionStats& ps, std::vector<ClusterSummary>& summaries) {
  CleanLog total;
  MeshDiagnosis& din = total.input;
  din.vertices = nv;
  din.faces = ps.faces.triangles;
  din.shells = ps.shells;
  din.invalid_vertices = ps.nonfinite_vertices;
  std::vector<std::pair<uint32_t, uint32_t>> input_boundary;
  for (ClusterSummary& s : summaries) {
    add_scoped_counts(din, s.input);
    total.input_intersecting_pairs += s.input_intersecting_pairs;
    input_boundary.insert(input_boundary.end(), s.input_boundary.begin(), s.input_boundary.end());
    s.input_boundary = {};
    add_clean_counts(total, s.clean);
  }
  din.duplicate_vertices = ps.vertices_welded;
  din.boundary_loops = count_edge_loops(input_boundary);
  total.vertices_welded = ps.vertices_welded;
  total.invalid_vertices_dropped = ps.nonfinite_vertices;
  total.invalid_faces_dropped = ps.faces.invalid_faces + ps.faces_at_nonfinite;
  for (const auto& [faces, area] : ps.dropped_components) total.removed_components.push_back({faces, area});
  if (summaries.size() == 1) {
    const CleanLog& c = summaries[0].clean;
    total.components_in = c.components_in;
    total.components_joined = c.components_joined;
    total.vertices_snapped = c.vertices_snapped;
    total.join_tolerance = c.join_tolerance;
    total.median_edge_length = c.median_edge_length;
    total.removed_components.insert(total.removed_components.end(), c.removed_components.begin(),
                                    c.removed_components.end());
  } else {
    total.components_in = ps.shells;
    total.components_joined = ps.components_joined;
    total.vertices_snapped = ps.vertices_snapped;
    total.join_tolerance = ps.join_tolerance;
    total.median_edge_length = ps.median_edge_length;
  }
  return total;
}

}  // namespace

ClusterOutputs clean_clusters(const RunInput& run, Partition& part, RunReporter& report) {
  const auto t0 = Clock::now();
  const MappedPly& in = run.in();
  const uint32_t nc = part.cells->cell_count();
  const ClusterPlan plan = run.plan.cluster_plan(nc);
  const std::string& folder = run.temp_path();
  const std::size_t buf = std::max<std::size_t>(1 << 16, run.plan.buffer_bytes / (4 * std::max<uint32_t>(1, nc)));
  ClusterOutputs o;
  o.full = std::make_unique<ChunkStore>(folder, "full", nc, buf);
  o.pre = std::make_unique<ChunkStore>(folder, "pre", nc, buf);
  o.band = std::make_unique<ChunkStore>(folder, "band", nc, buf);
  o.rim = std::make_unique<ChunkStore>(folder, "rim", nc, 1 << 16);
  o.created = std::make_unique<ChunkStore>(folder, "created", nc, 1 << 16);
  o.native = std::make_unique<ChunkStore>(folder, "native", nc, 1 << 16);
  o.created_attributes = std::make_unique<ChunkStore>(folder, "created_attributes", nc, 1 << 16);
  if (!run.face_attributes().empty()) {
    o.full_source = std::make_unique<ChunkStore>(folder, "full_source", nc, buf / 4);
    o.pre_source = std::make_unique<ChunkStore>(folder, "pre_source", nc, buf / 4);
  }
  const ClusterStores stores = o.stores();
  o.summaries.resize(nc);
  std::atomic<uint32_t> done{0};
  std::mutex progress_lock;
  report.progress("clusters", 0, nc);
  tbb::task_arena arena(static_cast<int>(run.plan.in_flight));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, nc, 1), [&](const tbb::blocked_range<uint32_t>& range) {
      for (uint32_t c = range.begin(); c < range.end(); ++c) {
        // Isolated: a thread waiting inside the cluster's own parallel loops must not start
        // another cluster, or more clusters than planned would be in memory at once.
        tbb::this_task_arena::isolate([&] { o.summaries[c] = process_cluster(in, part, c, plan, stores); });
        part.chunks->remove(c);
        trim_heap();
        in.release_pages();  // the vertices it read; others fault in again from the page cache
        const uint32_t d = ++done;
        std::lock_guard<std::mutex> lock(progress_lock);
        // After the clusters, the rest of a run took about 1.7x the cluster stage (27M faces,
        // docs/benchmarks.md): the estimate of the whole run follows from the clusters' pace.
        const double el = since(t0);
        report.predict_total((report.elapsed() - el) + el / d * nc * 2.7);
        report.progress("clusters", d, nc);
      }
    });
  });
  for (ChunkStore* st : {o.full.get(), o.pre.get(), o.band.get(), o.rim.get(), o.created.get(), o.native.get(),
                         o.created_attributes.get(), o.full_source.get(), o.pre_source.get()})
    if (st) st->flush();
  in.release_pages();
  in.check_unchanged();
  o.created_per_cluster.resize(nc);
  for (uint32_t c = 0; c < nc; ++c) o.created_per_cluster[c] = o.summaries[c].created_vertices;
  o.seconds = since(t0);
  report.step("clusters", o.seconds, JsonFields().add("clusters", nc).add("in_flight", run.plan.in_flight), take_stage_peak());
  for (const ClusterSummary& s : o.summaries)
    report.routine("cluster", s.seconds_load + s.seconds_diagnose + s.seconds_clean + s.seconds_simplify, to_json(s));
  if (nc > 1 || run.plan.fixed_cluster_faces)
    for (const ClusterSummary& s : o.summaries) report.log() << log_text(s);
  o.log = sum_clusters(run.plan.vertices, part.stats, o.summaries);
  return o;
}

}  // namespace gravifix
