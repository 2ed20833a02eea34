#include "stitch_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "id_rank.hpp"
#include "mesh/edge_map.hpp"
#include "mesh/union_find.hpp"
#include "stream/ply_writer.hpp"
#include "stage_peak.hpp"
#include "vertex_bits.hpp"

namespace gravifix {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

template <class T>
std::vector<T> read_all(const ChunkStore& store, uint32_t c) {
  const std::vector<char> b = store.read(c);
  std::vector<T> out(b.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), b.data(), out.size() * sizeof(T));
  return out;
}

}  // namespace

StitchResult stitch_and_write(const MappedPly& in, const KdCells& cells, uint32_t nc, const ClusterStores& st,
                              const std::vector<uint64_t>& created_per_cluster, uint32_t max_iterations,
                              const std::string& clean_path, const std::vector<std::string>& comments,
                              bool recompute_normals) {
  StitchResult R;
  const uint64_t nv = in.vertex_count();

  // --- new vertex ids: after the input's, cluster by cluster, then the band's ------------------------
  auto t0 = Clock::now();
  std::vector<uint64_t> base(nc + 1, 0);
  std::vector<NewVertex> created;
  PropertyBlock created_attributes = run_attributes(in);  // per created vertex, when the input has attributes
  const uint32_t stride = created_attributes.stride;
  for (uint32_t c = 0; c < nc; ++c) {
    base[c] = created.size();
    auto v = read_all<NewVertex>(*st.created, c);
    if (v.size() != created_per_cluster[c]) throw std::logic_error("run: created-vertex chunk of a cluster is short");
    created.insert(created.end(), v.begin(), v.end());
    if (stride) {
      const std::vector<char> a = st.created_attributes->read(c);
      if (a.size() != v.size() * stride) throw std::logic_error("run: created-vertex attributes of a cluster are short");
      created_attributes.bytes.insert(created_attributes.bytes.end(), a.begin(), a.end());
    }
  }
  base[nc] = created.size();
  auto resolve_cluster = [&](uint32_t id, uint32_t c) -> uint32_t {
    return (id & OutFace::kNewVertex) ? static_cast<uint32_t>(nv + base[c] + (id & ~OutFace::kNewVertex)) : id;
  };

  // --- the band: every cluster's frozen faces, with the interior faces at its rim as frozen ghosts
  // (so the band sees whole fans at the rim vertices and can change any band face) ---------------------
  std::vector<OutFace> band_out;        // vertex ids: global, or kNewVertex | k among band_created
  std::vector<uint32_t> band_cell;      // per band_out face: the kd cell of its centroid
  std::vector<NewVertex> band_created;
  std::vector<uint32_t> band_native;    // native half-edges a pinch exposed in the band, ids as in band_out
  std::unordered_set<uint64_t> unnative;  // edges (global ids) of faces the band removed at pinches
  {
    std::vector<FaceRecord> recs;
    std::vector<uint32_t> rim;
    for (uint32_t c = 0; c < nc; ++c) {
      for (FaceRecord f : read_all<FaceRecord>(*st.band, c)) {
        for (uint32_t& v : f.v) v = resolve_cluster(v, c);
        recs.push_back(f);
      }
      auto v = read_all<uint32_t>(*st.rim, c);
      rim.insert(rim.end(), v.begin(), v.end());
    }
    std::sort(rim.begin(), rim.end());
    rim.erase(std::unique(rim.begin(), rim.end()), rim.end());
    R.band_faces = recs.size();
    R.band_rim_vertices = rim.size();
    if (!recs.empty()) {
      uint32_t serial = 0;
      for (FaceRecord& f : recs) f.face = serial++;
      for (uint32_t c = 0; c < nc && !rim.empty(); ++c)
        for (const OutFace& f : read_all<OutFace>(*st.full, c)) {
          if (!std::binary_search(rim.begin(), rim.end(), f.v[0]) && !std::binary_search(rim.begin(), rim.end(), f.v[1]) &&
              !std::binary_search(rim.begin(), rim.end(), f.v[2]))
            continue;
          recs.push_back({serial++ | FaceRecord::kGhost,
                          {resolve_cluster(f.v[0], c), resolve_cluster(f.v[1], c), resolve_cluster(f.v[2], c)}});
        }
      LocalMesh L = local_mesh(in, recs.data(), recs.size(), &created, &created_attributes);
      recs.clear();
      recs.shrink_to_fit();
      for (uint8_t g : L.ghost) R.band_frozen_faces += g;
      CleanOptions co;
      co.max_iterations = max_iterations;
      co.frozen_faces = &L.ghost;
      co.keep_all_components = true;
      co.verify = false;
      CleanResult r = clean_mesh(L.mesh, co);
      R.band_clean = r.log;
      const std::vector<uint32_t> gid = result_vertex_ids(r, L.global_vertex, band_created, &created_attributes);
      // The clusters reported the native edges as they tagged them. The band may have widened a
      // native hole at a pinch on a wall since: the edges of the faces it removed there are no
      // longer native, and the edges that exposed are.
      for (auto [a, b] : r.native_exposed)
        if (!(gid[a] & OutFace::kNewVertex) && !(gid[b] & OutFace::kNewVertex)) band_native.insert(band_native.end(), {gid[a], gid[b]});
      for (uint32_t o : r.pinch_removed_faces) {
        if (L.ghost[o]) continue;
        for (int k = 0; k < 3; ++k)
          unnative.insert(edge_key(L.global_vertex[L.mesh.triangles[3 * std::size_t(o) + k]],
                                   L.global_vertex[L.mesh.triangles[3 * std::size_t(o) + (k + 1) % 3]]));
      }
      for (auto [a, b] : r.native_edges)  // still native after the band: kept
        if (!(gid[a] & OutFace::kNewVertex) && !(gid[b] & OutFace::kNewVertex)) unnative.erase(edge_key(gid[a], gid[b]));
      for (std::size_t f = 0; f < r.mesh.face_count(); ++f) {
        const uint32_t o = r.original_face[f];
        if (o != kNoVertex && L.ghost[o]) continue;  // an interior face: written with its cluster
        OutFace of{};
        double centre[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) {
          const uint32_t u = r.mesh.triangles[3 * f + k];
          of.v[k] = gid[u];
          for (int a = 0; a < 3; ++a) centre[a] += r.mesh.positions[3 * std::size_t(u) + a] / 3.0;
        }
        of.filled = r.mesh.face_flags.empty() ? 0 : r.mesh.face_flags[f];
        band_out.push_back(of);
        band_cell.push_back(std::isfinite(centre[0] + centre[1] + centre[2]) ? cells.cell_of(centre) : 0);
      }
    }
  }
  // The band's faces are written with the cell of their centroid, after its interior: the clean
  // file's faces then follow the cells, and with vertices numbered by first use, a block of faces
  // reads a compact range of vertices (the band last would reach across the whole file).
  std::vector<std::size_t> band_start(nc + 1, 0);
  {
    std::vector<uint32_t> at(band_out.size());
    for (std::size_t i = 0; i < at.size(); ++i) at[i] = static_cast<uint32_t>(i);
    std::stable_sort(at.begin(), at.end(), [&](uint32_t a, uint32_t b) { return band_cell[a] < band_cell[b]; });
    std::vector<OutFace> sorted(band_out.size());
    for (std::size_t i = 0; i < at.size(); ++i) {
      sorted[i] = band_out[at[i]];
      ++band_start[std::min(band_cell[at[i]], nc - 1) + 1];
    }
    band_out.swap(sorted);
    for (uint32_t c = 0; c < nc; ++c) band_start[c + 1] += band_start[c];
    std::vector<uint32_t>().swap(band_cell);
  }
  R.band_created_vertices = band_created.size();
  R.seconds_band = since(t0);
  R.peak_band = take_stage_peak();
  trim_heap();
  t0 = Clock::now();
  created.insert(created.end(), band_created.begin(), band_created.end());
  band_created.clear();
  const uint64_t total = nv + created.size();
  if (total >= OutFace::kNewVertex) throw std::length_error(in.path() + ": too many vertices for 31-bit ids");
  auto resolve = resolve_cluster;
  auto position = [&](uint32_t g, double p[3]) {
    if (g < nv) in.position(g, p);
    else std::memcpy(p, created[g - nv].p, 3 * sizeof(double));
  };
  std::optional<Provenance> mark;
  if (stride) mark.emplace(created_attributes);
  auto vertex_attributes = [&](uint32_t g, uint8_t* out) {  // an input vertex's (stride > 0)
    in.attributes(g, out);
    mark->set(out, g);
  };
  // Every stage's faces, in output order: cell by cell, its interior then its share of the band.
  // The input pages a cell's faces read go back after it.
  auto for_each_face = [&](const ChunkStore& store, auto&& fn) {
    for (uint32_t c = 0; c < nc; ++c) {
      for (const OutFace& f : read_all<OutFace>(store, c)) fn(f, c);
      for (std::size_t i = band_start[c]; i < band_start[c + 1]; ++i) fn(band_out[i], nc);
      in.release_pages();
    }
  };

  // --- components ---------------------------------------------------------------------------------
  UnionFind uf(total);
  for_each_face(*st.full, [&](const OutFace& f, uint32_t c) {
    uf.unite(resolve(f.v[0], c), resolve(f.v[1], c));
    uf.unite(resolve(f.v[0], c), resolve(f.v[2], c));
  });
  std::unordered_map<uint32_t, std::pair<double, uint64_t>> comp;  // root -> (area, faces)
  for_each_face(*st.full, [&](const OutFace& f, uint32_t c) {
    double p[3][3];
    for (int k = 0; k < 3; ++k) position(resolve(f.v[k], c), p[k]);
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    auto& e = comp[uf.find(resolve(f.v[0], c))];
    e.first += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    ++e.second;
  });
  R.components = comp.size();
  uint32_t largest = kNoVertex;
  for (const auto& [r, e] : comp)
    if (largest == kNoVertex || e.first > comp[largest].first || (e.first == comp[largest].first && r < largest))
      largest = r;
  {
    std::vector<std::pair<double, uint64_t>> dropped;
    for (const auto& [r, e] : comp)
      if (r != largest) dropped.push_back(e);
    std::sort(dropped.begin(), dropped.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second > b.second;
    });
    for (const auto& [area, faces] : dropped) R.dropped.push_back({faces, area});
  }
  // The kept component as a bit per vertex: the union-find (4 B per vertex) goes before the
  // output ids (4 B per vertex) come.
  VertexBits kept(total);
  for (uint64_t g = 0; g < total; ++g)
    if (uf.find(static_cast<uint32_t>(g)) == largest) kept.set(g);
  uf = UnionFind(0);
  auto kept_face = [&](const OutFace& f, uint32_t c) { return kept[resolve(f.v[0], c)]; };
  // Clean vertex ids by first use in the output's face order (see band_start); the writer walks
  // the faces again in the same order and writes each vertex at its first use.
  std::vector<uint32_t> out_id(total, kNoVertex);
  for_each_face(*st.full, [&](const OutFace& f, uint32_t c) {
    if (!kept_face(f, c)) return;
    ++R.clean_faces;
    R.filled_faces += f.filled != 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t g = resolve(f.v[k], c);
      if (out_id[g] == kNoVertex) out_id[g] = static_cast<uint32_t>(R.clean_vertices++);
    }
  });
  R.seconds_components = since(t0);

  // --recompute-normals: `layout` gets nx ny nz when it has none; the sums of the kept faces' cross
  // products per clean vertex.
  auto clean_normals = [&](PropertyBlock& layout) {
    if (!normal_fields(layout).present())
      for (const char* name : {"nx", "ny", "nz"})
        if (layout.find(name) < 0) layout.add(name, PlyScalar::float32);
    std::vector<float> sum;
    if (!normal_fields(layout).present()) return sum;  // an integer nx: left as it is
    sum.assign(3 * R.clean_vertices, 0.0f);
    for_each_face(*st.full, [&](const OutFace& f, uint32_t c) {
      if (!kept_face(f, c)) return;
      double p[3][3];
      uint32_t g[3];
      for (int k = 0; k < 3; ++k) position(g[k] = resolve(f.v[k], c), p[k]);
      const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
      const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
      const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      if (!std::isfinite(n[0] + n[1] + n[2])) return;
      for (int k = 0; k < 3; ++k)
        for (int d = 0; d < 3; ++d) sum[3 * std::size_t(out_id[g[k]]) + d] += static_cast<float>(n[d]);
    });
    return sum;
  };

  // --- the clean mesh, streamed -----------------------------------------------------------------------
  t0 = Clock::now();
  {
    PlyLayout layout;
    layout.vertices = R.clean_vertices;
    layout.faces = R.clean_faces;
    layout.double_precision = in.double_precision();
    layout.colors = in.has_colors();
    layout.quality = in.has_quality();
    layout.face_flags = true;
    layout.vertex_attributes = created_attributes.layout();
    const std::vector<float> normals = recompute_normals ? clean_normals(layout.vertex_attributes) : std::vector<float>();
    const NormalFields nf = normal_fields(layout.vertex_attributes);
    WriteOptions wo;
    wo.comments = comments;
    if (recompute_normals) wo.comments.push_back("nx ny nz: area-weighted normals of this mesh (--recompute-normals)");
    const std::vector<RawElement> extra = in.extra_elements();
    wo.extra_elements = &extra;
    PlyStreamWriter w(clean_path, layout, wo);
    std::vector<uint8_t> a(layout.vertex_attributes.stride);
    VertexBits written(total);
    uint64_t next = 0;
    for_each_face(*st.full, [&](const OutFace& f, uint32_t c) {
      if (!kept_face(f, c)) return;
      for (int k = 0; k < 3; ++k) {
        const uint32_t g = resolve(f.v[k], c);
        if (written[g]) continue;
        written.set(g);
        if (out_id[g] != next++) throw std::logic_error("run: clean vertex order differs between passes");
        double p[3];
        uint8_t rgba[4] = {255, 255, 255, 255};
        float q = 0;
        if (g < nv) {
          in.position(g, p);
          if (layout.colors) in.color(g, rgba);
          if (layout.quality) q = in.quality(g);
          if (stride) vertex_attributes(g, a.data());
        } else {
          const NewVertex& x = created[g - nv];
          std::memcpy(p, x.p, sizeof p);
          std::memcpy(rgba, x.rgba, 4);
          q = x.quality;
          if (stride) std::memcpy(a.data(), created_attributes.of(g - nv), stride);
        }
        if (!normals.empty()) {
          const float* n = &normals[3 * std::size_t(out_id[g])];
          const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
          for (int d = 0; d < 3; ++d)
            if (len > 0 || a.size() > stride) set_value(layout.vertex_attributes, a.data(), nf.axis[d], len > 0 ? n[d] / len : 0.0);
        }
        w.vertex(p, rgba, q, a.data());
      }
    });
    for_each_face(*st.full, [&](const OutFace& f, uint32_t c) {
      if (!kept_face(f, c)) return;
      const uint32_t v[3] = {out_id[resolve(f.v[0], c)], out_id[resolve(f.v[1], c)], out_id[resolve(f.v[2], c)]};
      w.face(v, static_cast<uint8_t>(f.filled));
    });
    in.check_unchanged();  // not renamed into place when made from a changed input
    w.commit();
  }
  in.release_pages();
  R.seconds_write = since(t0);

  // --- native edges in clean ids ---------------------------------------------------------------------
  for (uint32_t c = 0; c <= nc; ++c) {  // c == nc: the band's
    const auto e = c < nc ? read_all<uint32_t>(*st.native, c) : band_native;
    for (std::size_t i = 0; i + 1 < e.size(); i += 2) {
      if (c < nc && !unnative.empty() && !(e[i] & OutFace::kNewVertex) && !(e[i + 1] & OutFace::kNewVertex) &&
          unnative.count(edge_key(e[i], e[i + 1])))
        continue;
      const uint32_t a = out_id[resolve(e[i], c)], b = out_id[resolve(e[i + 1], c)];
      // Undirected: a cluster tags an edge in the winding its face had then, and the band may
      // flip that face later for a consistent orientation (a flap stored twice on a rim, through
      // 1000-face clusters: its two native edges were then "missing" and "open" at once).
      if (a != kNoVertex && b != kNoVertex) R.native_edges.push_back({std::min(a, b), std::max(a, b)});
    }
  }
  std::sort(R.native_edges.begin(), R.native_edges.end());
  R.native_edges.erase(std::unique(R.native_edges.begin(), R.native_edges.end()), R.native_edges.end());

  // --- the stitched pre-simplified mesh ---------------------------------------------------------------
  t0 = Clock::now();
  std::vector<uint32_t> tris;  // global ids first
  std::vector<uint8_t> flags;
  for_each_face(*st.pre, [&](const OutFace& f, uint32_t c) {
    if (!kept_face(f, c)) return;
    for (int k = 0; k < 3; ++k) tris.push_back(resolve(f.v[k], c));
    flags.push_back(static_cast<uint8_t>(f.filled));
  });
  IdRank rank(tris.empty() ? 1 : *std::min_element(tris.begin(), tris.end()),
              tris.empty() ? 0 : *std::max_element(tris.begin(), tris.end()));
  for (uint32_t v : tris) rank.mark(v);
  rank.finish();
  const std::vector<uint32_t> ids = rank.ids();
  IndexedMesh& S = R.stitched;
  S.double_precision = in.double_precision();
  S.positions.resize(3 * ids.size());
  if (in.has_colors()) S.colors.resize(4 * ids.size());
  if (in.has_quality()) S.quality.resize(ids.size());
  S.attributes = created_attributes.layout();
  S.attributes.bytes.resize(ids.size() * stride);
  R.stitched_clean_index.resize(ids.size());
  for (std::size_t i = 0, next_release = 0; i < ids.size(); ++i) {
    const uint32_t g = ids[i];
    if (g >= next_release) in.release_pages(), next_release = std::size_t(g) + (std::size_t(1) << 20);  // ids ascend
    position(g, &S.positions[3 * i]);
    if (g < nv) {
      if (in.has_colors()) in.color(g, &S.colors[4 * i]);
      if (in.has_quality()) S.quality[i] = in.quality(g);
      if (stride) vertex_attributes(g, S.attributes.of(i));
    } else {
      if (in.has_colors()) std::memcpy(&S.colors[4 * i], created[g - nv].rgba, 4);
      if (in.has_quality()) S.quality[i] = created[g - nv].quality;
      if (stride) std::memcpy(S.attributes.of(i), created_attributes.of(g - nv), stride);
    }
    R.stitched_clean_index[i] = out_id[g];
  }
  for (uint32_t& v : tris) v = rank(v);
  S.triangles = std::move(tris);
  S.face_flags = std::move(flags);
  in.release_pages();
  R.seconds_stitch = since(t0);
  return R;
}

}  // namespace gravifix
