#include "stitch_stage.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "concurrent_union_find.hpp"
#include "face_attribute_table.hpp"
#include "id_rank.hpp"
#include "mesh/edge_map.hpp"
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
  /// cell(c, cluster c's interior faces) for every cell, in order.
  template <class Cell>
  void for_each_cell(const ChunkStore& store, Cell&& cell) const {
    for_each_cluster_records<OutFace>(store, nc, [&](uint32_t c, const std::vector<OutFace>& interior) {
      cell(c, interior);
      in.release_pages();
    });
  }
  /// fn(f, c, source) for every face of cell c (the band's with c = nc), c in order, with the
  /// face's source input triangle from `sources` (the store's parallel one, or kNoSourceFace
  /// throughout when null); then after_cell(c).
  template <class Fn, class After>
  void for_each_with_source(const ChunkStore& store, const ChunkStore* sources, Fn&& fn, After&& after_cell) const {
    for_each_cell(store, [&](uint32_t c, const std::vector<OutFace>& interior) {
      const std::vector<uint32_t> src = sources ? read_records<uint32_t>(*sources, c) : std::vector<uint32_t>();
      if (sources && src.size() != interior.size()) throw std::logic_error("run: face sources of a cluster are short");
      for (std::size_t i = 0; i < interior.size(); ++i) fn(interior[i], c, sources ? src[i] : kNoSourceFace);
      for (std::size_t i = band.cell_start[c]; i < band.cell_start[c + 1]; ++i)
        fn(band.out[i], nc, band.out_source.empty() ? kNoSourceFace : band.out_source[i]);
      after_cell(c);
    });
  }
  template <class Fn>
  void for_each_with_source(const ChunkStore& store, const ChunkStore* sources, Fn&& fn) const {
    for_each_with_source(store, sources, std::forward<Fn>(fn), [](uint32_t) {});
  }
  /// fn(f, c) for every face of cell c (the band's with c = nc), c in order.
  template <class Fn>
  void for_each(const ChunkStore& store, Fn&& fn) const {
    for_each_with_source(store, nullptr, [&](const OutFace& f, uint32_t c, uint32_t) { fn(f, c); });
  }
  double area(const OutFace& f, uint32_t c) const {
    double p[3][3];
    for (int k = 0; k < 3; ++k) position(resolve(f.v[k], c), p[k]);
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
};

// Components by union-find over every output face; the largest by area (the lower root on a tie)
// is kept, the others are listed largest first. Returns the kept component as a bit per vertex,
// with the clean mesh's counts in `R`. A root is the lowest id of its set whatever the order of
// the unions, so each cell's faces are united in parallel and one pass counts the components;
// the areas, a second pass reading every face's corners in order, are needed only when there is
// more than one.
VertexBits keep_largest_component(const OutputFaces& F, const ChunkStore& full, StitchResult& R) {
  ConcurrentUnionFind uf(F.total);
  VertexBits used(F.total);
  std::atomic<uint64_t> faces{0}, filled{0};
  auto unite = [&](const OutFace* f, std::size_t n, uint32_t c) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      uint64_t k = 0;
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const uint32_t g[3] = {F.resolve(f[i].v[0], c), F.resolve(f[i].v[1], c), F.resolve(f[i].v[2], c)};
        uf.unite(g[0], g[1]);
        uf.unite(g[0], g[2]);
        for (uint32_t v : g) used.set_atomic(v);
        k += f[i].filled != 0;
      }
      filled += k;
      faces += r.size();
    });
  };
  F.for_each_cell(full, [&](uint32_t c, const std::vector<OutFace>& interior) {
    unite(interior.data(), interior.size(), c);
    unite(F.band.out.data() + F.band.cell_start[c], F.band.cell_start[c + 1] - F.band.cell_start[c], F.nc);
  });
  R.components = tbb::parallel_reduce(
      tbb::blocked_range<uint64_t>(0, F.total, 1 << 16), uint64_t(0),
      [&](const tbb::blocked_range<uint64_t>& r, uint64_t n) {
        for (uint64_t g = r.begin(); g < r.end(); ++g) n += used[g] && uf.find(static_cast<uint32_t>(g)) == g;
        return n;
      },
      std::plus<uint64_t>());
  if (R.components <= 1) {
    R.clean_faces = faces;
    R.filled_faces = filled;
    R.clean_vertices = used.count();
    return used;
  }
  struct Component {
    double area = 0;
    uint64_t faces = 0, filled = 0;
  };
  std::unordered_map<uint32_t, Component> comp;  // by root
  F.for_each(full, [&](const OutFace& f, uint32_t c) {
    Component& e = comp[uf.find(F.resolve(f.v[0], c))];
    e.area += F.area(f, c);
    ++e.faces;
    e.filled += f.filled != 0;
  });
  uint32_t largest = kNoVertex;
  for (const auto& [r, e] : comp)
    if (largest == kNoVertex || e.area > comp[largest].area || (e.area == comp[largest].area && r < largest))
      largest = r;
  std::vector<std::pair<double, uint64_t>> dropped;
  for (const auto& [r, e] : comp)
    if (r != largest) dropped.push_back({e.area, e.faces});
  std::sort(dropped.begin(), dropped.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second > b.second;
  });
  for (const auto& [area, n] : dropped) R.dropped.push_back({n, area});
  R.clean_faces = comp[largest].faces;
  R.filled_faces = comp[largest].filled;
  // A bit per vertex: the union-find (4 B per vertex) goes before the output ids (4 B) come.
  used = VertexBits();
  VertexBits kept(F.total);
  for (uint64_t g = 0; g < F.total; ++g)
    if (uf.find(static_cast<uint32_t>(g)) == largest) kept.set(g);
  R.clean_vertices = kept.count();
  return kept;
}

// The clean file's vertex records: the input's precision, colours and quality, the vertex
// attributes (raw, with input_index and created; docs/attributes.md), and with
// --recompute-normals the normalized sums of the kept faces' cross products.
class VertexRecords {
 public:
  VertexRecords(const OutputFaces& F, const PlyStreamWriter& w, const PropertyBlock& layout,
                const std::vector<float>& normal_sums)
      : F_(F), w_(w), layout_(layout), created_(F.band.created_attributes), sums_(normal_sums),
        nf_(normal_fields(layout)) {
    if (created_.stride) mark_.emplace(created_);
  }
  /// Vertex g's record (clean id o) into out; `a` is scratch of the layout's stride. Thread-safe.
  void encode(uint32_t g, uint32_t o, char* out, std::vector<uint8_t>& a) const {
    const uint32_t stride = created_.stride;
    a.resize(layout_.stride);
    double p[3];
    uint8_t rgba[4] = {255, 255, 255, 255};
    float q = 0;
    if (g < F_.nv) {
      F_.in.position(g, p);
      if (F_.in.has_colors()) F_.in.color(g, rgba);
      if (F_.in.has_quality()) q = F_.in.quality(g);
      if (stride) {
        F_.in.attributes(g, a.data());
        mark_->set(a.data(), g);
      }
    } else {
      const NewVertex& x = F_.band.created[g - F_.nv];
      std::memcpy(p, x.p, sizeof p);
      std::memcpy(rgba, x.rgba, 4);
      q = x.quality;
      if (stride) std::memcpy(a.data(), created_.of(g - F_.nv), stride);
    }
    if (!sums_.empty()) {
      const float* n = &sums_[3 * std::size_t(o)];
      const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
      // A vertex whose faces sum to zero keeps the scanner's normal, or 0 where there was none.
      for (int d = 0; d < 3; ++d)
        if (len > 0 || a.size() > stride) set_value(layout_, a.data(), nf_.axis[d], len > 0 ? n[d] / len : 0.0);
    }
    w_.encode_vertex(out, p, rgba, q, a.data());
  }

 private:
  const OutputFaces& F_;
  const PlyStreamWriter& w_;
  const PropertyBlock& layout_;
  const PropertyBlock& created_;
  const std::vector<float>& sums_;
  const NormalFields nf_;
  std::optional<Provenance> mark_;
};

// Vertices ids[i] as clean vertices first + i, encoded in parallel (their reads of the mapped
// input are the cost) and written a slice at a time.
void write_vertex_block(const VertexRecords& records, PlyStreamWriter& w, const MappedPly& in, uint64_t first,
                        const std::vector<uint32_t>& ids) {
  constexpr std::size_t kSlice = std::size_t(1) << 20;
  const std::size_t vb = w.vertex_bytes();
  std::vector<char> buf;
  for (std::size_t a = 0; a < ids.size(); a += kSlice) {
    const std::size_t n = std::min(kSlice, ids.size() - a);
    buf.resize(n * vb);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      std::vector<uint8_t> scratch;
      for (std::size_t i = r.begin(); i < r.end(); ++i)
        records.encode(ids[a + i], static_cast<uint32_t>(first + a + i), buf.data() + i * vb, scratch);
    });
    w.write_vertices(first + a, buf.data(), n);
    if (ids.size() > kSlice) in.release_pages();
  }
}

// --recompute-normals: the cross product of the face with corners g (clean ids v) added to each
// corner's sum (non-finite ones are left out).
void add_face_normal(const OutputFaces& F, const uint32_t g[3], const uint32_t v[3], std::vector<float>& sum) {
  double p[3][3];
  for (int k = 0; k < 3; ++k) F.position(g[k], p[k]);
  const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
  const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
  const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
  if (!std::isfinite(n[0] + n[1] + n[2])) return;
  for (int k = 0; k < 3; ++k)
    for (int d = 0; d < 3; ++d) sum[3 * std::size_t(v[k]) + d] += static_cast<float>(n[d]);
}

// The clean mesh, streamed in one pass over the faces (the writer places vertices and faces in
// their own sections, the counts being known): binary, the input's vertex properties
// (VertexRecords), the `filled` flag, the input's extra elements. Clean vertex ids go by first
// use in the output's face order, and each cell's new vertices are written as a block after its
// faces are seen; with --recompute-normals all vertices wait until every face's normal is summed.
// Also marks the proven faces as they are written (ProvenFaces), and takes the dropped ones'
// hashes off the clusters' sums. Returns the clean id per global id (kNoVertex: not in the clean
// mesh).
std::vector<uint32_t> write_clean(const OutputFaces& F, const ChunkStore& full, const ChunkStore* full_source,
                                  const FaceAttributeTable& fa, const VertexBits& kept,
                                  const std::vector<ClusterSummary>& clusters, const std::string& clean_path,
                                  std::vector<std::string> comments, StitchResult& R, bool recompute_normals) {
  const MappedPly& in = F.in;
  PlyLayout layout;
  layout.vertices = R.clean_vertices;
  layout.faces = R.clean_faces;
  layout.double_precision = in.double_precision();
  layout.colors = in.has_colors();
  layout.quality = in.has_quality();
  layout.face_flags = true;
  layout.face_attributes = fa.layout();
  layout.vertex_attributes = F.band.created_attributes.layout();
  PropertyBlock& va = layout.vertex_attributes;
  // --recompute-normals: float nx ny nz when the input has none; an integer nx is left as it is.
  if (recompute_normals && !normal_fields(va).present())
    for (const char* name : {"nx", "ny", "nz"})
      if (va.find(name) < 0) va.add(name, PlyScalar::float32);
  std::vector<float> sum;
  if (recompute_normals && normal_fields(va).present()) sum.assign(3 * R.clean_vertices, 0.0f);
  if (recompute_normals) comments.push_back("nx ny nz: area-weighted normals of this mesh (--recompute-normals)");
  WriteOptions wo;
  wo.comments = comments;
  const std::vector<RawElement> extra = in.extra_elements();
  wo.extra_elements = &extra;
  PlyStreamWriter w(clean_path, layout, wo);
  const VertexRecords records(F, w, va, sum);
  std::vector<uint32_t> out_id(F.total, kNoVertex);
  std::vector<uint32_t> fresh;  // global ids by clean id, from clean id `first` on
  uint64_t next = 0, first = 0, face = 0;
  for (const ClusterSummary& s : clusters) R.proven.hash += s.proven_hash;
  F.for_each_with_source(
      full, full_source,
      [&](const OutFace& f, uint32_t c, uint32_t source) {
        const uint32_t g[3] = {F.resolve(f.v[0], c), F.resolve(f.v[1], c), F.resolve(f.v[2], c)};
        const bool proven = c < F.nc && clusters[c].proven_faces && !f.filled;
        if (!kept[g[0]]) {
          if (proven) {
            double p[3][3];
            for (int k = 0; k < 3; ++k) F.position(g[k], p[k]);
            R.proven.hash -= face_geometry_hash(p[0], p[1], p[2]);
          }
          return;
        }
        if (proven) R.proven.set(face), ++R.proven.count;
        ++face;
        uint32_t v[3];
        for (int k = 0; k < 3; ++k) {
          if (out_id[g[k]] == kNoVertex) out_id[g[k]] = static_cast<uint32_t>(next++), fresh.push_back(g[k]);
          v[k] = out_id[g[k]];
        }
        w.face(v, static_cast<uint8_t>(f.filled), fa.empty() ? nullptr : fa.of(source));
        if (!sum.empty()) add_face_normal(F, g, v, sum);
      },
      [&](uint32_t) {
        if (!sum.empty()) return;
        write_vertex_block(records, w, in, first, fresh);
        first = next;
        fresh.clear();
      });
  if (!sum.empty()) write_vertex_block(records, w, in, 0, fresh);
  if (next != R.clean_vertices) throw std::logic_error("run: clean vertex count differs between passes");
  fa.release_pages();
  in.check_unchanged();  // not renamed into place when made from a changed input
  w.commit();
  in.release_pages();
  return out_id;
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
  const auto start = Clock::now();
  auto t0 = start;
  const VertexBits kept = keep_largest_component(F, *st.full, R);
  R.seconds_components = since(t0);
  t0 = Clock::now();
  const std::vector<uint32_t> out_id =
      write_clean(F, *st.full, st.full_source, run.face_attributes(), kept, clusters.summaries, clean_path, comments, R,
                  run.plan.recompute_normals);
  R.seconds_write = since(t0);
  native_edges_in_clean_ids(F, *st.native, out_id, R);
  t0 = Clock::now();
  stitch_presimplified(F, *st.pre, st.pre_source, run.face_attributes(), kept, out_id, R);
  R.seconds_stitch = since(t0);
  trim_heap();
  clean.removed_components.insert(clean.removed_components.end(), R.dropped.begin(), R.dropped.end());
  report.step("stitch and write clean", since(start), to_json(R, clean_path),
              take_stage_peak());
  report.log() << "stitched: " << R.components << " component(s), kept the largest: " << R.clean_vertices
               << " vertices, " << R.clean_faces << " faces -> " << clean_path << "\n";
  return R;
}

}  // namespace gravifix
