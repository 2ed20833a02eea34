#include "cluster_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_set>

#include "id_rank.hpp"
#include "levels.hpp"
#include "mesh/edge_map.hpp"
#include "mesh/self_intersections.hpp"
#include "simplify/qem_simplify.hpp"

namespace gravifix {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

PropertyBlock run_attributes(const MappedPly& mesh) {
  return mesh.attribute_layout().empty() ? PropertyBlock{} : provenance_layout(mesh.attribute_layout());
}

LocalMesh local_mesh(const MappedPly& mesh, const FaceRecord* rec, std::size_t n, const std::vector<NewVertex>* created,
                     const PropertyBlock* created_attributes) {
  LocalMesh L;
  uint32_t lo = UINT32_MAX, hi = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) lo = std::min(lo, rec[i].v[k]), hi = std::max(hi, rec[i].v[k]);
  IdRank rank(lo, hi);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) rank.mark(rec[i].v[k]);
  rank.finish();
  std::vector<uint32_t>& gv = L.global_vertex;
  gv = rank.ids();
  IndexedMesh& m = L.mesh;
  m.double_precision = mesh.double_precision();
  m.positions.resize(3 * gv.size());
  if (mesh.has_colors()) m.colors.resize(4 * gv.size());
  if (mesh.has_quality()) m.quality.resize(gv.size());
  m.attributes = run_attributes(mesh);
  PropertyBlock& A = m.attributes;
  A.bytes.resize(gv.size() * A.stride);
  const uint64_t nv = mesh.vertex_count();
  std::optional<Provenance> mark;
  if (A.stride) mark.emplace(A);
  uint64_t next_release = uint64_t(1) << 20;
  for (std::size_t i = 0; i < gv.size(); ++i) {
    // Ids ascend, so the file is read front to back: what is behind goes back every 1M vertex ids
    // (the band's vertices span the whole file, a page each; they would all stay resident).
    if (gv[i] >= next_release) {
      mesh.release_pages();
      next_release = uint64_t(gv[i]) + (uint64_t(1) << 20);
    }
    if (gv[i] >= nv) {
      const NewVertex& x = created->at(gv[i] - nv);
      std::memcpy(&m.positions[3 * i], x.p, sizeof x.p);
      if (mesh.has_colors()) std::memcpy(&m.colors[4 * i], x.rgba, 4);
      if (mesh.has_quality()) m.quality[i] = x.quality;
      if (A.stride) std::memcpy(A.of(i), created_attributes->of(gv[i] - nv), A.stride);
      continue;
    }
    mesh.position(gv[i], &m.positions[3 * i]);
    if (mesh.has_colors()) mesh.color(gv[i], &m.colors[4 * i]);
    if (mesh.has_quality()) m.quality[i] = mesh.quality(gv[i]);
    if (A.stride) {
      mesh.attributes(gv[i], A.of(i));
      mark->set(A.of(i), gv[i]);
    }
  }
  m.triangles.resize(3 * n);
  L.global_face.resize(n);
  L.ghost.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k)
      m.triangles[3 * i + k] = rank(rec[i].v[k]);
    L.global_face[i] = rec[i].index();
    L.ghost[i] = rec[i].ghost() ? 1 : 0;
  }
  return L;
}

std::vector<uint8_t> counted_vertices(const LocalMesh& L) {
  const std::size_t nv = L.global_vertex.size();
  std::vector<uint32_t> lowest(nv, UINT32_MAX);
  std::vector<uint8_t> owned(nv, 0);
  for (std::size_t f = 0; f < L.global_face.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = L.mesh.triangles[3 * f + k];
      if (L.global_face[f] < lowest[v]) lowest[v] = L.global_face[f], owned[v] = !L.ghost[f];
    }
  return owned;
}

uint64_t counted_pairs(const LocalMesh& L, const std::vector<std::pair<uint32_t, uint32_t>>& pairs) {
  uint64_t n = 0;
  for (auto [a, b] : pairs) n += !L.ghost[L.global_face[a] < L.global_face[b] ? a : b];
  return n;
}

std::vector<uint32_t> result_vertex_ids(const CleanResult& r, const std::vector<uint32_t>& global_vertex,
                                        std::vector<NewVertex>& created, PropertyBlock* created_attributes) {
  const PropertyBlock& A = r.mesh.attributes;
  const bool attributes = created_attributes && !A.empty();
  std::vector<uint32_t> gid(r.mesh.vertex_count());
  std::vector<uint8_t> taken(global_vertex.size(), 0);
  for (std::size_t u = 0; u < gid.size(); ++u) {
    const uint32_t o = r.original_vertex[u];
    if (o != kNoVertex && !taken[o]) {
      taken[o] = 1;
      gid[u] = global_vertex[o];
      continue;
    }
    NewVertex x{};
    std::memcpy(x.p, &r.mesh.positions[3 * u], sizeof x.p);
    if (r.mesh.has_colors()) std::memcpy(x.rgba, &r.mesh.colors[4 * u], 4);
    else x.rgba[0] = x.rgba[1] = x.rgba[2] = x.rgba[3] = 255;
    x.quality = r.mesh.quality.empty() ? 0.0f : r.mesh.quality[u];
    gid[u] = OutFace::kNewVertex | static_cast<uint32_t>(created.size());
    created.push_back(x);
    if (attributes) {
      created_attributes->append_from(A, u);
      if (o == kNoVertex) Provenance(A).set(created_attributes->of(created_attributes->items() - 1), UINT32_MAX);
    }
  }
  return gid;
}

namespace {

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

ClusterSummary process_cluster(const MappedPly& mesh, const Partition& part, uint32_t c, const ClusterPlan& plan,
                               const ClusterStores& out) {
  ClusterSummary s;
  s.cluster = c;
  auto t0 = Clock::now();
  LocalMesh L;
  std::vector<char> bytes = part.chunks->read(c);
  L = local_mesh(mesh, reinterpret_cast<const FaceRecord*>(bytes.data()), bytes.size() / sizeof(FaceRecord));
  std::size_t nv = L.global_vertex.size(), nf = L.global_face.size();
  for (uint8_t g : L.ghost) s.ghost_faces += g;
  s.owned_faces = nf - s.ghost_faces;
  s.seconds_load = since(t0);
  if (nf == 0) return s;

  // Frozen: ghosts, and own faces within two rings of a vertex another cluster's faces use.
  std::vector<uint8_t> shared(nv, 0), near(nv, 0), frozen(nf, 0);
  for (std::size_t v = 0; v < nv; ++v) shared[v] = part.shared[L.global_vertex[v]];
  const uint32_t* T = L.mesh.triangles.data();
  for (std::size_t f = 0; f < nf; ++f)
    if (shared[T[3 * f]] || shared[T[3 * f + 1]] || shared[T[3 * f + 2]])
      near[T[3 * f]] = near[T[3 * f + 1]] = near[T[3 * f + 2]] = 1;
  for (std::size_t f = 0; f < nf; ++f) {
    frozen[f] = L.ghost[f] || near[T[3 * f]] || near[T[3 * f + 1]] || near[T[3 * f + 2]];
    s.frozen_faces += frozen[f] && !L.ghost[f];
  }

  // The input's diagnosis, each element counted in one cluster only.
  t0 = Clock::now();
  std::vector<uint8_t> cv = counted_vertices(L);
  std::vector<uint8_t> cf(nf);
  for (std::size_t f = 0; f < nf; ++f) cf[f] = !L.ghost[f];
  DiagnoseScope scope;
  scope.counted_vertex = &cv;
  scope.counted_face = &cf;
  scope.boundary_edges = &s.input_boundary;
  s.input = diagnose_mesh(L.mesh, nullptr, &scope);
  for (auto& [a, b] : s.input_boundary) a = L.global_vertex[a], b = L.global_vertex[b];
  std::vector<std::pair<uint32_t, uint32_t>> pairs = find_self_intersections(L.mesh).pairs;
  s.input_intersecting_pairs = counted_pairs(L, pairs);
  s.seconds_diagnose = since(t0);

  std::unordered_set<uint64_t> handed_edges;  // of faces handed over: their edges are not native
  std::unordered_set<uint32_t> handed_corners;  // their finite corners (global ids): band rim
  // A face at a NaN/Inf vertex is removed by every clean that holds it, and the hole refilled: on
  // the border (frozen, or a ghost) two clusters would both do it. Every such face goes to the
  // band as it is (once, from its owner), and the cluster goes on without it: the faces around
  // one NaN vertex are placed by their finite corners and can fall into different clusters, and
  // a hole is only closed by a pass that removed all of them (one that removed some left an
  // outline through the NaN vertex, which no patch can use: seen as an open 3-edge hole).
  if (!plan.single && has_nonfinite_vertex(L)) {
    const FaceRecord* rec = reinterpret_cast<const FaceRecord*>(bytes.data());
    std::vector<FaceRecord> keep;
    std::vector<uint8_t> keep_frozen;
    bool removed = false;
    for (std::size_t f = 0; f < nf; ++f) {
      bool finite = true;
      for (int k = 0; k < 3; ++k) {
        const double* p = &L.mesh.positions[3 * std::size_t(L.mesh.triangles[3 * f + k])];
        finite &= std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
      }
      if (!finite) {
        if (!L.ghost[f]) out.band->append(c, &rec[f], sizeof rec[f]), ++s.band_faces;
        for (int k = 0; k < 3; ++k) {
          handed_edges.insert(edge_key(rec[f].v[k], rec[f].v[(k + 1) % 3]));
          const double* p = &L.mesh.positions[3 * std::size_t(L.mesh.triangles[3 * f + k])];
          if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) handed_corners.insert(rec[f].v[k]);
        }
        removed = true;
        continue;
      }
      keep.push_back(rec[f]);
      keep_frozen.push_back(frozen[f]);
    }
    if (removed) {
      L = local_mesh(mesh, keep.data(), keep.size());
      frozen.swap(keep_frozen);
      nv = L.global_vertex.size();
      nf = L.global_face.size();
      T = L.mesh.triangles.data();
      pairs = find_self_intersections(L.mesh).pairs;
      cv = counted_vertices(L);  // the native-edge rule below indexes the new local mesh
    }
  }
  bytes.clear();
  bytes.shrink_to_fit();

  t0 = Clock::now();
  CleanOptions co;
  co.max_iterations = plan.max_iterations;
  co.input_pairs = &pairs;
  co.verify = false;
  if (!plan.single) {
    co.frozen_faces = &frozen;
    co.keep_all_components = true;
    co.defer_blocked_defects = true;
  }
  CleanResult r = clean_mesh(L.mesh, co);
  // A created hole the loop left open (it undid a fill whose patches met the surface in more
  // pairs than the defects they replaced: its frozen border kept it from removing more) can be
  // closed by no later pass: its faces are interior, and the band would see only the part of its
  // outline at its rim, and fill that (a patch over a partial outline, which met itself and was
  // refilled the same way every iteration). Its input faces go to the band as they were, with
  // two rings: the cluster is cleaned again with them frozen. (A second try for a hole that
  // opens elsewhere then.)
  for (int round = 0; round < 2 && !plan.single && loop_may_have_left_holes(r.log); ++round) {
    const std::vector<uint32_t> hand = faces_at_open_holes(L.mesh, r);
    if (hand.empty()) break;
    for (uint32_t f : hand) frozen[f] = 1;
    s.handed_open_hole_faces += hand.size();
    r = clean_mesh(L.mesh, co);
  }
  s.clean = r.log;
  pairs.clear();
  pairs.shrink_to_fit();
  s.seconds_clean = since(t0);

  const std::size_t rv = r.mesh.vertex_count(), rf = r.mesh.face_count();
  std::vector<NewVertex> created;
  PropertyBlock created_attributes = r.mesh.attributes.layout();
  std::vector<uint32_t> gid = result_vertex_ids(r, L.global_vertex, created, &created_attributes);
  s.created_vertices = created.size();
  if (!created.empty()) out.created->append(c, created.data(), created.size() * sizeof(NewVertex));
  if (!created_attributes.bytes.empty())
    out.created_attributes->append(c, created_attributes.bytes.data(), created_attributes.bytes.size());

  // Native edges this cluster counts (its counted vertex rule on the lower end).
  {
    std::vector<uint32_t> pairs_out;
    for (auto [a, b] : r.native_edges) {
      const uint32_t oa = r.original_vertex[a], ob = r.original_vertex[b];
      if (oa == kNoVertex || ob == kNoVertex) continue;
      const uint32_t lower = L.global_vertex[oa] < L.global_vertex[ob] ? oa : ob;
      if (!cv[lower]) continue;
      if (!handed_edges.empty() && handed_edges.count(edge_key(L.global_vertex[oa], L.global_vertex[ob]))) continue;
      pairs_out.push_back(gid[a]);
      pairs_out.push_back(gid[b]);
    }
    if (!pairs_out.empty()) out.native->append(c, pairs_out.data(), pairs_out.size() * sizeof(uint32_t));
  }

  // Split the result into band faces (frozen, unchanged) and the interior.
  IndexedMesh interior;
  std::vector<uint32_t> interior_gid;          // per interior vertex
  std::vector<uint32_t> to_interior(rv, kNoVertex);
  std::vector<uint8_t> in_band(rv, 0);
  auto to_band = [&](std::size_t f) {
    const uint32_t o = r.original_face[f];
    return (o != kNoVertex && frozen[o]) || (!r.face_deferred.empty() && r.face_deferred[f]);
  };
  for (std::size_t f = 0; f < rf; ++f) {
    const uint32_t o = r.original_face[f];
    if (!to_band(f) || (o != kNoVertex && L.ghost[o])) continue;
    FaceRecord rec{o != kNoVertex ? L.global_face[o] : 0, {gid[r.mesh.triangles[3 * f]], gid[r.mesh.triangles[3 * f + 1]], gid[r.mesh.triangles[3 * f + 2]]}};
    out.band->append(c, &rec, sizeof rec);
    for (int k = 0; k < 3; ++k) in_band[r.mesh.triangles[3 * f + k]] = 1;
    ++s.band_faces;
  }
  // The corners of handed faces are on the band's rim: the faces around them go to the band as
  // ghosts (the hole the band opens is closed against them) and they stay out of pre-simplification.
  if (!handed_corners.empty())
    for (std::size_t u = 0; u < rv; ++u)
      if (!(gid[u] & OutFace::kNewVertex) && handed_corners.count(gid[u])) in_band[u] = 1;
  std::vector<OutFace> full;
  for (std::size_t f = 0; f < rf; ++f) {
    if (to_band(f)) continue;
    OutFace of{};
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = r.mesh.triangles[3 * f + k];
      of.v[k] = gid[u];
      if (to_interior[u] == kNoVertex) {
        to_interior[u] = static_cast<uint32_t>(interior_gid.size());
        interior_gid.push_back(gid[u]);
        interior.positions.insert(interior.positions.end(), &r.mesh.positions[3 * u], &r.mesh.positions[3 * u] + 3);
        if (r.mesh.has_colors())
          interior.colors.insert(interior.colors.end(), &r.mesh.colors[4 * u], &r.mesh.colors[4 * u] + 4);
        if (!r.mesh.quality.empty()) interior.quality.push_back(r.mesh.quality[u]);
      }
      interior.triangles.push_back(to_interior[u]);
    }
    of.filled = r.mesh.face_flags.empty() ? 0 : r.mesh.face_flags[f];
    interior.face_flags.push_back(static_cast<uint8_t>(of.filled));
    full.push_back(of);
  }
  s.interior_faces = full.size();
  if (!full.empty()) out.full->append(c, full.data(), full.size() * sizeof(OutFace));

  std::vector<uint8_t> locked(interior_gid.size(), 0);
  {
    std::vector<uint32_t> rim;
    for (std::size_t u = 0; u < rv; ++u)
      if (in_band[u] && to_interior[u] != kNoVertex) {
        locked[to_interior[u]] = 1;
        rim.push_back(gid[u]);
      }
    s.rim_vertices = rim.size();
    if (!rim.empty()) out.rim->append(c, rim.data(), rim.size() * sizeof(uint32_t));
  }
  r = CleanResult();

  // Pre-simplification of the interior, the shared vertices locked. What the clean needed goes
  // first: the QEM pass is the cluster's largest allocation, and two clusters are in flight.
  t0 = Clock::now();
  s.pre_vertices_in = s.pre_vertices_out = interior_gid.size();
  const uint64_t target = std::max<uint64_t>(
      s.rim_vertices + 4, static_cast<uint64_t>(plan.keep_ratio * double(interior_gid.size())));
  const bool simplify = plan.keep_ratio < 1.0 && target < interior_gid.size();
  if (!simplify && !full.empty()) out.pre->append(c, full.data(), full.size() * sizeof(OutFace));
  L = LocalMesh();
  for (auto* a : {&shared, &near, &frozen, &cv, &cf, &in_band}) std::vector<uint8_t>().swap(*a);
  std::vector<uint32_t>().swap(to_interior);
  std::vector<uint32_t>().swap(gid);
  std::vector<NewVertex>().swap(created);
  std::vector<OutFace>().swap(full);
  handed_edges = {};
  bool simplified = false;
  if (simplify) {
    const MeshDiagnosis d = diagnose_mesh(interior);
    if (d.nonmanifold_edges || d.nonmanifold_vertices || d.inconsistent_edges) {
      s.pre_skipped_not_manifold = true;  // QEM needs a manifold; the global pass gets it as is
    } else {
      SimplifyOptions so;
      so.targets = {target};
      so.locked = &locked;
      SimplifyResult sr = simplify_levels(interior, so);  // guarded where collapses would cross
      s.pre_guarded_faces = sr.guarded_faces;
      s.pre_guard_rejections = sr.rejections.intersection;
      if (!sr.levels.empty()) {
        const SimplifyLevel& lv = sr.levels.front();
        std::vector<OutFace> pre(lv.mesh.face_count());
        for (std::size_t f = 0; f < pre.size(); ++f) {
          for (int k = 0; k < 3; ++k) pre[f].v[k] = interior_gid[lv.original_index[lv.mesh.triangles[3 * f + k]]];
          pre[f].filled = lv.mesh.face_flags.empty() ? 0 : lv.mesh.face_flags[f];
        }
        s.pre_vertices_out = lv.mesh.vertex_count();
        s.pre_faces = pre.size();
        if (!pre.empty()) out.pre->append(c, pre.data(), pre.size() * sizeof(OutFace));
        simplified = true;
      }
    }
  }
  if (!simplified) {
    s.pre_faces = s.interior_faces;
    if (simplify) {  // not done after all: the interior as it is
      std::vector<OutFace> pre(interior.face_count());
      for (std::size_t f = 0; f < pre.size(); ++f) {
        for (int k = 0; k < 3; ++k) pre[f].v[k] = interior_gid[interior.triangles[3 * f + k]];
        pre[f].filled = interior.face_flags[f];
      }
      if (!pre.empty()) out.pre->append(c, pre.data(), pre.size() * sizeof(OutFace));
    }
  }
  s.seconds_simplify = since(t0);
  return s;
}

}  // namespace gravifix
