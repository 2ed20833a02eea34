#include "band_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "face_attribute_table.hpp"
#include "local_mesh.hpp"
#include "mesh/edge_map.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"

namespace gravifix {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Every cluster's created vertices, in cluster order: the base of each cluster's global ids.
void gather_created(const ClusterStores& st, uint32_t nc, const std::vector<uint64_t>& created_per_cluster, BandResult& B) {
  B.cluster_base.assign(nc + 1, 0);
  const uint32_t stride = B.created_attributes.stride;
  for (uint32_t c = 0; c < nc; ++c) {
    B.cluster_base[c] = B.created.size();
    auto v = read_records<NewVertex>(*st.created, c);
    if (v.size() != created_per_cluster[c]) throw std::logic_error("run: created-vertex chunk of a cluster is short");
    B.created.insert(B.created.end(), v.begin(), v.end());
    if (stride) {
      const std::vector<char> a = st.created_attributes->read(c);
      if (a.size() != v.size() * stride) throw std::logic_error("run: created-vertex attributes of a cluster are short");
      B.created_attributes.bytes.insert(B.created_attributes.bytes.end(), a.begin(), a.end());
    }
  }
  B.cluster_base[nc] = B.created.size();
}

// The band's face records, global ids: every cluster's band faces, numbered in order, then as
// ghosts the interior faces with a corner on the rim (a vertex the band shares with an interior).
// `source` (when not null) gets each band face's input triangle, by its number.
std::vector<FaceRecord> band_records(const MappedPly& in, uint32_t nc, const ClusterStores& st, BandResult& B,
                                     std::vector<uint32_t>* source) {
  const uint64_t nv = in.vertex_count();
  std::vector<FaceRecord> recs;
  std::vector<uint32_t> rim;
  for (uint32_t c = 0; c < nc; ++c) {
    for (FaceRecord f : read_records<FaceRecord>(*st.band, c)) {
      for (uint32_t& v : f.v) v = global_id(B, nv, v, c);
      recs.push_back(f);
    }
    auto v = read_records<uint32_t>(*st.rim, c);
    rim.insert(rim.end(), v.begin(), v.end());
  }
  std::sort(rim.begin(), rim.end());
  rim.erase(std::unique(rim.begin(), rim.end()), rim.end());
  B.faces = recs.size();
  B.rim_vertices = rim.size();
  if (recs.empty()) return recs;
  uint32_t serial = 0;
  for (FaceRecord& f : recs) {
    if (source) source->push_back(f.index() == kMadeBandFace ? kNoSourceFace : f.index());
    f.face = serial++;
  }
  auto on_rim = [&](uint32_t v) { return std::binary_search(rim.begin(), rim.end(), v); };
  for (uint32_t c = 0; c < nc && !rim.empty(); ++c)
    for (const OutFace& f : read_records<OutFace>(*st.full, c)) {
      if (!on_rim(f.v[0]) && !on_rim(f.v[1]) && !on_rim(f.v[2])) continue;
      recs.push_back({serial++ | FaceRecord::kGhost,
                      {global_id(B, nv, f.v[0], c), global_id(B, nv, f.v[1], c), global_id(B, nv, f.v[2], c)}});
    }
  return recs;
}

// The clusters reported the native edges as they tagged them. The band may have widened a native
// hole at a pinch on a wall since: the edges of the faces it removed there are no longer native,
// and the edges that exposed are.
void correct_native_edges(const LocalMesh& L, const CleanResult& r, const std::vector<uint32_t>& gid, BandResult& B) {
  auto both_input = [&](uint32_t a, uint32_t b) { return !(gid[a] & OutFace::kNewVertex) && !(gid[b] & OutFace::kNewVertex); };
  for (auto [a, b] : r.native_exposed)
    if (both_input(a, b)) B.native.insert(B.native.end(), {gid[a], gid[b]});
  for (uint32_t o : r.pinch_removed_faces) {
    if (L.ghost[o]) continue;
    for (int k = 0; k < 3; ++k)
      B.unnative.insert(edge_key(L.global_vertex[L.mesh.triangles[3 * std::size_t(o) + k]],
                                 L.global_vertex[L.mesh.triangles[3 * std::size_t(o) + (k + 1) % 3]]));
  }
  for (auto [a, b] : r.native_edges)  // still native after the band: kept
    if (both_input(a, b)) B.unnative.erase(edge_key(gid[a], gid[b]));
}

// The band's own faces of the clean result (not the interior ghosts: those are written with their
// cluster), each with the kd cell of its centroid.
void collect_band_faces(const LocalMesh& L, const CleanResult& r, const std::vector<uint32_t>& gid, const KdCells& cells,
                        const std::vector<uint32_t>& source, std::vector<uint32_t>& cell_of_face, BandResult& B) {
  for (std::size_t f = 0; f < r.mesh.face_count(); ++f) {
    const uint32_t o = r.original_face[f];
    if (o != kNoVertex && L.ghost[o]) continue;
    OutFace of{};
    double centre[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = r.mesh.triangles[3 * f + k];
      of.v[k] = gid[u];
      for (int a = 0; a < 3; ++a) centre[a] += r.mesh.positions[3 * std::size_t(u) + a] / 3.0;
    }
    of.filled = r.mesh.face_flags.empty() ? 0 : r.mesh.face_flags[f];
    B.out.push_back(of);
    if (!source.empty()) B.out_source.push_back(o != kNoVertex ? source[L.global_face[o]] : kNoSourceFace);
    cell_of_face.push_back(std::isfinite(centre[0] + centre[1] + centre[2]) ? cells.cell_of(centre) : 0);
  }
}

// The band's faces are written with the cell of their centroid, after its interior: the clean
// file's faces then follow the cells, and with vertices numbered by first use, a block of faces
// reads a compact range of vertices (the band last would reach across the whole file).
void group_by_cell(uint32_t nc, const std::vector<uint32_t>& cell_of_face, BandResult& B) {
  B.cell_start.assign(nc + 1, 0);
  std::vector<uint32_t> at(B.out.size());
  for (std::size_t i = 0; i < at.size(); ++i) at[i] = static_cast<uint32_t>(i);
  std::stable_sort(at.begin(), at.end(), [&](uint32_t a, uint32_t b) { return cell_of_face[a] < cell_of_face[b]; });
  std::vector<OutFace> sorted(B.out.size());
  std::vector<uint32_t> source(B.out_source.size());
  for (std::size_t i = 0; i < at.size(); ++i) {
    sorted[i] = B.out[at[i]];
    if (!source.empty()) source[i] = B.out_source[at[i]];
    ++B.cell_start[std::min(cell_of_face[at[i]], nc - 1) + 1];
  }
  B.out.swap(sorted);
  B.out_source.swap(source);
  for (uint32_t c = 0; c < nc; ++c) B.cell_start[c + 1] += B.cell_start[c];
}

}  // namespace

BandResult clean_band(const RunInput& run, const KdCells& cells, const ClusterOutputs& clusters, CleanLog& clean,
                      RunReporter& report) {
  report.progress("band and stitch", 0, 1);
  const MappedPly& in = run.in();
  const uint32_t nc = cells.cell_count();
  const ClusterStores st = clusters.stores();
  BandResult B;
  const auto t0 = Clock::now();
  B.created_attributes = run_attributes(in);
  gather_created(st, nc, clusters.created_per_cluster, B);
  std::vector<uint32_t> cell_of_face;  // per B.out face
  std::vector<NewVertex> band_created;
  {
    std::vector<uint32_t> source;  // per band face number
    std::vector<FaceRecord> recs = band_records(in, nc, st, B, run.face_attributes().empty() ? nullptr : &source);
    if (!recs.empty()) {
      LocalMesh L = local_mesh(in, recs.data(), recs.size(), &B.created, &B.created_attributes);
      std::vector<FaceRecord>().swap(recs);
      for (uint8_t g : L.ghost) B.frozen_faces += g;
      CleanOptions co;
      co.max_iterations = run.plan.max_iterations;
      co.frozen_faces = &L.ghost;
      co.keep_all_components = true;
      co.verify = false;
      const CleanResult r = clean_mesh(L.mesh, co);
      B.clean = r.log;
      // The band's made vertices' attributes go straight after the clusters', as band_created
      // goes after B.created.
      const std::vector<uint32_t> gid = result_vertex_ids(r, L.global_vertex, band_created, &B.created_attributes);
      correct_native_edges(L, r, gid, B);
      collect_band_faces(L, r, gid, cells, source, cell_of_face, B);
    }
  }
  group_by_cell(nc, cell_of_face, B);
  B.created_vertices = band_created.size();
  B.created.insert(B.created.end(), band_created.begin(), band_created.end());
  B.seconds = since(t0);
  B.peak = take_stage_peak();
  trim_heap();
  add_clean_counts(clean, B.clean);
  report.step("band", B.seconds, to_json(B), B.peak);
  if (nc > 1) report.log() << log_text(B);
  return B;
}

}  // namespace gravifix
