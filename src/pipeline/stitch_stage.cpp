#include "stitch_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "face_attribute_table.hpp"
#include "id_rank.hpp"
#include "mesh/edge_map.hpp"
#include "mesh/union_find.hpp"
#include "run_plan.hpp"
#include "run_report.hpp"
#include "core/memory.hpp"
#include "stream/ply_writer.hpp"
#include "vertex_bits.hpp"

namespace gravifix {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Every stage's faces with global vertex ids, in output order: cell by cell, its interior then
// its share of the band. The input pages a cell's faces read go back after it.
struct OutputFaces {
  const MappedPly& in;
  uint32_t nc;
  const BandResult& band;
  uint64_t nv = in.vertex_count();
  uint64_t total = nv + band.created.size();  // input and created vertices

  uint32_t resolve(uint32_t id, uint32_t c) const { return global_id(band, nv, id, c); }
  void position(uint32_t g, double p[3]) const {
    if (g < nv) in.position(g, p);
    else std::memcpy(p, band.created[g - nv].p, 3 * sizeof(double));
  }
  // As for_each, with each face's source input triangle from `sources` (the store's parallel one,
  // or kNoSourceFace throughout when null): fn(face, cluster, source).
  template <class Fn>
  void for_each_with_source(const ChunkStore& store, const ChunkStore* sources, Fn&& fn) const {
    for (uint32_t c = 0; c < nc; ++c) {
      const std::vector<OutFace> faces = read_records<OutFace>(store, c);
      const std::vector<uint32_t> src = sources ? read_records<uint32_t>(*sources, c) : std::vector<uint32_t>();
      if (sources && src.size() != faces.size()) throw std::logic_error("run: face sources of a cluster are short");
      for (std::size_t i = 0; i < faces.size(); ++i) fn(faces[i], c, sources ? src[i] : kNoSourceFace);
      for (std::size_t i = band.cell_start[c]; i < band.cell_start[c + 1]; ++i)
        fn(band.out[i], nc, band.out_source.empty() ? kNoSourceFace : band.out_source[i]);
      in.release_pages();
    }
  }
  template <class Fn>
  void for_each(const ChunkStore& store, Fn&& fn) const {
    for (uint32_t c = 0; c < nc; ++c) {
      for (const OutFace& f : read_records<OutFace>(store, c)) fn(f, c);
      for (std::size_t i = band.cell_start[c]; i < band.cell_start[c + 1]; ++i) fn(band.out[i], nc);
      in.release_pages();
    }
  }
};

// Components by union-find over every output face; the largest by area (the lower root on a tie)
// is kept, the others are listed largest first. Returns the kept component as a bit per vertex.
VertexBits keep_largest_component(const OutputFaces& F, const ChunkStore& full, StitchResult& R) {
  UnionFind uf(F.total);
  F.for_each(full, [&](const OutFace& f, uint32_t c) {
    uf.unite(F.resolve(f.v[0], c), F.resolve(f.v[1], c));
    uf.unite(F.resolve(f.v[0], c), F.resolve(f.v[2], c));
  });
  std::unordered_map<uint32_t, std::pair<double, uint64_t>> comp;  // root -> (area, faces)
  F.for_each(full, [&](const OutFace& f, uint32_t c) {
    double p[3][3];
    for (int k = 0; k < 3; ++k) F.position(F.resolve(f.v[k], c), p[k]);
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    auto& e = comp[uf.find(F.resolve(f.v[0], c))];
    e.first += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    ++e.second;
  });
  R.components = comp.size();
  uint32_t largest = kNoVertex;
  for (const auto& [r, e] : comp)
    if (largest == kNoVertex || e.first > comp[largest].first || (e.first == comp[largest].first && r < largest))
      largest = r;
  std::vector<std::pair<double, uint64_t>> dropped;
  for (const auto& [r, e] : comp)
    if (r != largest) dropped.push_back(e);
  std::sort(dropped.begin(), dropped.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second > b.second;
  });
  for (const auto& [area, faces] : dropped) R.dropped.push_back({faces, area});
  // A bit per vertex: the union-find (4 B per vertex) goes before the output ids (4 B) come.
  VertexBits kept(F.total);
  for (uint64_t g = 0; g < F.total; ++g)
    if (uf.find(static_cast<uint32_t>(g)) == largest) kept.set(g);
  return kept;
}

// Clean vertex ids by first use in the output's face order (BandResult::cell_start); the writer
// walks the faces again in the same order and writes each vertex at its first use.
// Also marks the proven faces as they are numbered (ProvenFaces), and takes the dropped ones' hashes
// off the clusters' sums.
std::vector<uint32_t> number_by_first_use(const OutputFaces& F, const ChunkStore& full, const VertexBits& kept,
                                          const std::vector<ClusterSummary>& clusters, StitchResult& R) {
  std::vector<uint32_t> out_id(F.total, kNoVertex);
  for (const ClusterSummary& s : clusters) R.proven.hash += s.proven_hash;
  F.for_each(full, [&](const OutFace& f, uint32_t c) {
    const bool proven = c < F.nc && clusters[c].proven_faces && !f.filled;
    if (!kept[F.resolve(f.v[0], c)]) {
      if (proven) {
        double p[3][3];
        for (int k = 0; k < 3; ++k) F.position(F.resolve(f.v[k], c), p[k]);
        R.proven.hash -= face_geometry_hash(p[0], p[1], p[2]);
      }
      return;
    }
    if (proven) R.proven.set(R.clean_faces), ++R.proven.count;
    ++R.clean_faces;
    R.filled_faces += f.filled != 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t g = F.resolve(f.v[k], c);
      if (out_id[g] == kNoVertex) out_id[g] = static_cast<uint32_t>(R.clean_vertices++);
    }
  });
  return out_id;
}

// --recompute-normals: `layout` gets float nx ny nz when it has none; returns the sums of the kept
// faces' cross products per clean vertex (3 floats each; empty for an integer nx, left as it is).
std::vector<float> clean_normal_sums(const OutputFaces& F, const ChunkStore& full, const VertexBits& kept,
                                     const std::vector<uint32_t>& out_id, uint64_t clean_vertices, PropertyBlock& layout) {
  if (!normal_fields(layout).present())
    for (const char* name : {"nx", "ny", "nz"})
      if (layout.find(name) < 0) layout.add(name, PlyScalar::float32);
  std::vector<float> sum;
  if (!normal_fields(layout).present()) return sum;
  sum.assign(3 * clean_vertices, 0.0f);
  F.for_each(full, [&](const OutFace& f, uint32_t c) {
    if (!kept[F.resolve(f.v[0], c)]) return;
    double p[3][3];
    uint32_t g[3];
    for (int k = 0; k < 3; ++k) F.position(g[k] = F.resolve(f.v[k], c), p[k]);
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    if (!std::isfinite(n[0] + n[1] + n[2])) return;
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) sum[3 * std::size_t(out_id[g[k]]) + d] += static_cast<float>(n[d]);
  });
  return sum;
}

// The clean mesh, streamed: binary, the input's precision, colours and quality, the vertex
// attributes (raw, with input_index and created; docs/attributes.md), the `filled` flag, the
// input's extra elements.
void write_clean(const OutputFaces& F, const ChunkStore& full, const ChunkStore* full_source, const FaceAttributeTable& fa,
                 const VertexBits& kept, const std::vector<uint32_t>& out_id, const std::string& clean_path,
                 std::vector<std::string> comments, const StitchResult& R, bool recompute_normals) {
  const MappedPly& in = F.in;
  PlyLayout layout;
  layout.vertices = R.clean_vertices;
  layout.faces = R.clean_faces;
  layout.double_precision = in.double_precision();
  layout.colors = in.has_colors();
  layout.quality = in.has_quality();
  layout.face_flags = true;
  layout.face_attributes = fa.layout();
  const PropertyBlock& created_attributes = F.band.created_attributes;
  const uint32_t stride = created_attributes.stride;
  layout.vertex_attributes = created_attributes.layout();
  const std::vector<float> normals =
      recompute_normals ? clean_normal_sums(F, full, kept, out_id, R.clean_vertices, layout.vertex_attributes)
                        : std::vector<float>();
  const NormalFields nf = normal_fields(layout.vertex_attributes);
  if (recompute_normals) comments.push_back("nx ny nz: area-weighted normals of this mesh (--recompute-normals)");
  WriteOptions wo;
  wo.comments = comments;
  const std::vector<RawElement> extra = in.extra_elements();
  wo.extra_elements = &extra;
  PlyStreamWriter w(clean_path, layout, wo);
  std::vector<uint8_t> a(layout.vertex_attributes.stride);
  std::optional<Provenance> mark;
  if (stride) mark.emplace(created_attributes);
  VertexBits written(F.total);
  uint64_t next = 0;
  F.for_each(full, [&](const OutFace& f, uint32_t c) {
    if (!kept[F.resolve(f.v[0], c)]) return;
    for (int k = 0; k < 3; ++k) {
      const uint32_t g = F.resolve(f.v[k], c);
      if (written[g]) continue;
      written.set(g);
      if (out_id[g] != next++) throw std::logic_error("run: clean vertex order differs between passes");
      double p[3];
      uint8_t rgba[4] = {255, 255, 255, 255};
      float q = 0;
      if (g < F.nv) {
        in.position(g, p);
        if (layout.colors) in.color(g, rgba);
        if (layout.quality) q = in.quality(g);
        if (stride) {
          in.attributes(g, a.data());
          mark->set(a.data(), g);
        }
      } else {
        const NewVertex& x = F.band.created[g - F.nv];
        std::memcpy(p, x.p, sizeof p);
        std::memcpy(rgba, x.rgba, 4);
        q = x.quality;
        if (stride) std::memcpy(a.data(), created_attributes.of(g - F.nv), stride);
      }
      if (!normals.empty()) {
        const float* n = &normals[3 * std::size_t(out_id[g])];
        const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
        // A vertex whose faces sum to zero keeps the scanner's normal, or 0 where there was none.
        for (int d = 0; d < 3; ++d)
          if (len > 0 || a.size() > stride) set_value(layout.vertex_attributes, a.data(), nf.axis[d], len > 0 ? n[d] / len : 0.0);
      }
      w.vertex(p, rgba, q, a.data());
    }
  });
  F.for_each_with_source(full, full_source, [&](const OutFace& f, uint32_t c, uint32_t source) {
    if (!kept[F.resolve(f.v[0], c)]) return;
    const uint32_t v[3] = {out_id[F.resolve(f.v[0], c)], out_id[F.resolve(f.v[1], c)], out_id[F.resolve(f.v[2], c)]};
    w.face(v, static_cast<uint8_t>(f.filled), fa.empty() ? nullptr : fa.of(source));
  });
  fa.release_pages();
  in.check_unchanged();  // not renamed into place when made from a changed input
  w.commit();
  in.release_pages();
}

// The native edges the clusters tagged, corrected by the band (BandResult::unnative, ::native),
// in clean ids.
void native_edges_in_clean_ids(const OutputFaces& F, const ChunkStore& native, const std::vector<uint32_t>& out_id,
                               StitchResult& R) {
  const std::unordered_set<uint64_t>& unnative = F.band.unnative;
  for (uint32_t c = 0; c <= F.nc; ++c) {  // c == nc: the band's
    const auto e = c < F.nc ? read_records<uint32_t>(native, c) : F.band.native;
    for (std::size_t i = 0; i + 1 < e.size(); i += 2) {
      if (c < F.nc && !unnative.empty() && !(e[i] & OutFace::kNewVertex) && !(e[i + 1] & OutFace::kNewVertex) &&
          unnative.count(edge_key(e[i], e[i + 1])))
        continue;
      const uint32_t a = out_id[F.resolve(e[i], c)], b = out_id[F.resolve(e[i + 1], c)];
      // Undirected: a cluster tags an edge in the winding its face had then, and the band may
      // flip that face later for a consistent orientation (a flap stored twice on a rim, through
      // 1000-face clusters: its two native edges were then "missing" and "open" at once).
      if (a != kNoVertex && b != kNoVertex) R.native_edges.push_back({std::min(a, b), std::max(a, b)});
    }
  }
  std::sort(R.native_edges.begin(), R.native_edges.end());
  R.native_edges.erase(std::unique(R.native_edges.begin(), R.native_edges.end()), R.native_edges.end());
}

// The pre-simplified interiors and the band joined in memory, vertices in ascending global id:
// the global pass's input.
void stitch_presimplified(const OutputFaces& F, const ChunkStore& pre, const ChunkStore* pre_source,
                          const FaceAttributeTable& fa, const VertexBits& kept, const std::vector<uint32_t>& out_id,
                          StitchResult& R) {
  const MappedPly& in = F.in;
  std::vector<uint32_t> tris;  // global ids first
  std::vector<uint8_t> flags;
  R.stitched.face_attributes = fa.layout();
  F.for_each_with_source(pre, pre_source, [&](const OutFace& f, uint32_t c, uint32_t source) {
    if (!kept[F.resolve(f.v[0], c)]) return;
    for (int k = 0; k < 3; ++k) tris.push_back(F.resolve(f.v[k], c));
    flags.push_back(static_cast<uint8_t>(f.filled));
    if (!fa.empty()) fa.append(source, R.stitched.face_attributes);
  });
  fa.release_pages();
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
  const PropertyBlock& created_attributes = F.band.created_attributes;
  const uint32_t stride = created_attributes.stride;
  S.attributes = created_attributes.layout();
  S.attributes.bytes.resize(ids.size() * stride);
  std::optional<Provenance> mark;
  if (stride) mark.emplace(S.attributes);
  R.stitched_clean_index.resize(ids.size());
  for (std::size_t i = 0, next_release = 0; i < ids.size(); ++i) {
    const uint32_t g = ids[i];
    if (g >= next_release) in.release_pages(), next_release = std::size_t(g) + (std::size_t(1) << 20);  // ids ascend
    F.position(g, &S.positions[3 * i]);
    if (g < F.nv) {
      if (in.has_colors()) in.color(g, &S.colors[4 * i]);
      if (in.has_quality()) S.quality[i] = in.quality(g);
      if (stride) {
        in.attributes(g, S.attributes.of(i));
        mark->set(S.attributes.of(i), g);
      }
    } else {
      if (in.has_colors()) std::memcpy(&S.colors[4 * i], F.band.created[g - F.nv].rgba, 4);
      if (in.has_quality()) S.quality[i] = F.band.created[g - F.nv].quality;
      if (stride) std::memcpy(S.attributes.of(i), created_attributes.of(g - F.nv), stride);
    }
    R.stitched_clean_index[i] = out_id[g];
  }
  for (uint32_t& v : tris) v = rank(v);
  S.triangles = std::move(tris);
  S.face_flags = std::move(flags);
  in.release_pages();
}

}  // namespace

StitchResult stitch_and_write(const RunInput& run, const ClusterOutputs& clusters, const BandResult& band,
                              CleanLog& clean, RunReporter& report) {
  const MappedPly& in = run.in();
  const uint32_t nc = static_cast<uint32_t>(clusters.summaries.size());
  const ClusterStores st = clusters.stores();
  const std::string& clean_path = run.files.clean_path;
  const std::vector<std::string> comments = {
      "gravifix run: clean mesh of " + run.files.name,
      "face property 'filled' = 1 marks faces made by filling holes that cleaning created"};
  StitchResult R;
  const OutputFaces F{in, nc, band};
  if (F.total >= OutFace::kNewVertex) throw std::length_error(in.path() + ": too many vertices for 31-bit ids");
  auto t0 = Clock::now();
  const VertexBits kept = keep_largest_component(F, *st.full, R);
  const std::vector<uint32_t> out_id = number_by_first_use(F, *st.full, kept, clusters.summaries, R);
  R.seconds_components = since(t0);
  t0 = Clock::now();
  write_clean(F, *st.full, st.full_source, run.face_attributes(), kept, out_id, clean_path, comments, R,
              run.plan.recompute_normals);
  R.seconds_write = since(t0);
  native_edges_in_clean_ids(F, *st.native, out_id, R);
  t0 = Clock::now();
  stitch_presimplified(F, *st.pre, st.pre_source, run.face_attributes(), kept, out_id, R);
  R.seconds_stitch = since(t0);
  trim_heap();
  clean.removed_components.insert(clean.removed_components.end(), R.dropped.begin(), R.dropped.end());
  report.step("stitch and write clean", R.seconds_components + R.seconds_write + R.seconds_stitch, to_json(R, clean_path),
              take_stage_peak());
  report.log() << "stitched: " << R.components << " component(s), kept the largest: " << R.clean_vertices
               << " vertices, " << R.clean_faces << " faces -> " << clean_path << "\n";
  return R;
}

}  // namespace gravifix
