#include "partition.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>
#include <unordered_map>

#include "component_join.hpp"
#include "mesh/union_find.hpp"
#include "vertex_bits.hpp"

namespace gravifix {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr std::size_t kBlock = std::size_t(1) << 18;  // triangles decoded at a time
constexpr uint64_t kVertexSlice = uint64_t(1) << 20;

// Per-vertex exceptions — welded onto another vertex, or at a NaN/Inf coordinate — are few in a
// scan: a bit per vertex marks them and a sorted list holds the welded ones' targets, instead of a
// 4-byte map per vertex (120 MB at 30M vertices, held through the whole partition). A scan of
// unwelded triangles (every vertex a duplicate) costs 8 bytes per welded vertex instead.
class WeldMap {
 public:
  WeldMap() = default;
  WeldMap(uint64_t n, std::vector<std::pair<uint32_t, uint32_t>> pairs) : marked_(n), pairs_(std::move(pairs)) {
    std::sort(pairs_.begin(), pairs_.end());
    for (const auto& [v, to] : pairs_) marked_.set(v);
  }
  uint32_t operator()(uint32_t v) const {
    if (pairs_.empty() || !marked_[v]) return v;
    return std::lower_bound(pairs_.begin(), pairs_.end(), std::make_pair(v, 0u))->second;
  }
  // The same welds, then each snapped vertex (sorted by vertex) onto its target: what was
  // welded onto a snapped vertex follows it.
  WeldMap then(const std::vector<std::pair<uint32_t, uint32_t>>& snaps, uint64_t n) const {
    auto moved = [&](uint32_t v) {
      const auto it = std::lower_bound(snaps.begin(), snaps.end(), std::make_pair(v, 0u));
      return it != snaps.end() && it->first == v ? it->second : v;
    };
    std::vector<std::pair<uint32_t, uint32_t>> pairs;
    pairs.reserve(pairs_.size() + snaps.size());
    for (const auto& [v, to] : pairs_) pairs.push_back({v, moved(to)});
    pairs.insert(pairs.end(), snaps.begin(), snaps.end());
    return WeldMap(n, std::move(pairs));
  }

 private:
  VertexBits marked_;
  std::vector<std::pair<uint32_t, uint32_t>> pairs_;  // (welded vertex, the vertex it became)
};

}  // namespace

Partition partition_mesh(const MappedPly& mesh, const PartitionOptions& opt, const std::string& folder) {
  Partition part;
  PartitionStats& st = part.stats;
  const uint64_t nv = mesh.vertex_count();
  st.vertices = nv;
  auto t0 = Clock::now();

  // --- vertices: finite flags, bounds, a sample for the kd splits --------------------------------
  std::mutex merge;
  Box3 bounds;
  std::vector<uint64_t> nonfinite_ids;
  // Vertex passes go in slices of 1M vertices, each slice's pages given back after it.
  auto for_vertex_slices = [&](const auto& body) {
    for (uint64_t a = 0; a < nv; a += kVertexSlice) {
      tbb::parallel_for(tbb::blocked_range<uint64_t>(a, std::min(nv, a + kVertexSlice), 1 << 16), body);
      mesh.release_pages();
    }
  };
  for_vertex_slices([&](const tbb::blocked_range<uint64_t>& r) {
    Box3 b;
    std::vector<uint64_t> bad;
    for (uint64_t v = r.begin(); v < r.end(); ++v) {
      double p[3];
      mesh.position(v, p);
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) b.add(p);
      else bad.push_back(v);
    }
    std::lock_guard<std::mutex> lock(merge);
    bounds.add(b);
    nonfinite_ids.insert(nonfinite_ids.end(), bad.begin(), bad.end());
  });
  VertexBits nonfinite(nv);
  for (uint64_t v : nonfinite_ids) nonfinite.set(v);
  st.nonfinite_vertices = nonfinite_ids.size();
  std::vector<uint64_t>().swap(nonfinite_ids);
  auto finite = [&](uint64_t v) { return !nonfinite[v]; };
  part.bounds = bounds;
  const uint64_t stride = std::max<uint64_t>(1, nv / 1000000);
  std::vector<double> sample;
  for (uint64_t v = 0, next_release = kVertexSlice; v < nv; v += stride) {
    if (v >= next_release) mesh.release_pages(), next_release += kVertexSlice;
    if (finite(v)) {
      double p[3];
      mesh.position(v, p);
      sample.insert(sample.end(), p, p + 3);
    }
  }
  part.cells = std::make_unique<KdCells>(std::move(sample), std::clamp<uint32_t>(opt.clusters, 1, kMaxCells), bounds);
  const KdCells& kd = *part.cells;
  const uint32_t nc = kd.cell_count();
  mesh.release_pages();
  st.seconds_vertices = since(t0);

  // --- weld: identical coordinates are in the same cell; sort each cell's vertices there --------
  t0 = Clock::now();
  WeldMap weld;  // identity when not welding
  if (opt.weld && nv > 0) {
    static_assert(kMaxCells <= 65536, "cell ids are 16-bit here");
    std::vector<uint16_t> cell(nv);
    for_vertex_slices([&](const tbb::blocked_range<uint64_t>& r) {
      uint32_t hint = 0;
      for (uint64_t v = r.begin(); v < r.end(); ++v) {
        double p[3];
        mesh.position(v, p);
        if (finite(v)) hint = kd.cell_of(p, hint);
        cell[v] = finite(v) ? static_cast<uint16_t>(hint) : 0;
      }
    });
    std::vector<uint64_t> start(nc + 1, 0);
    for (uint64_t v = 0; v < nv; ++v)
      if (finite(v)) ++start[cell[v] + 1];
    for (uint32_t c = 0; c < nc; ++c) start[c + 1] += start[c];
    std::vector<uint32_t> ids(start[nc]);
    {
      std::vector<uint64_t> fill(start.begin(), start.end() - 1);
      for (uint64_t v = 0; v < nv; ++v)
        if (finite(v)) ids[fill[cell[v]]++] = static_cast<uint32_t>(v);
    }
    std::vector<uint16_t>().swap(cell);
    mesh.release_pages();
    std::vector<std::pair<uint32_t, uint32_t>> welded;
    tbb::parallel_for(uint32_t(0), nc, [&](uint32_t c) {
      struct Key {
        double p[3];
        uint32_t v;
      };
      std::vector<Key> keys(start[c + 1] - start[c]);
      for (std::size_t i = 0; i < keys.size(); ++i) {
        keys[i].v = ids[start[c] + i];
        mesh.position(keys[i].v, keys[i].p);
      }
      // By value (-0.0 == +0.0), ties by id: each group maps to its lowest id.
      std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
        for (int k = 0; k < 3; ++k)
          if (a.p[k] != b.p[k]) return a.p[k] < b.p[k];
        return a.v < b.v;
      });
      std::vector<std::pair<uint32_t, uint32_t>> found;
      for (std::size_t i = 1, first = 0; i < keys.size(); ++i) {
        if (keys[i].p[0] == keys[i - 1].p[0] && keys[i].p[1] == keys[i - 1].p[1] && keys[i].p[2] == keys[i - 1].p[2])
          found.push_back({keys[i].v, keys[first].v});
        else
          first = i;
      }
      mesh.release_pages();  // the cell's vertices lie all over the file
      std::lock_guard<std::mutex> lock(merge);
      welded.insert(welded.end(), found.begin(), found.end());
    });
    st.vertices_welded = welded.size();
    weld = WeldMap(nv, std::move(welded));
    mesh.release_pages();
  }
  st.seconds_weld = since(t0);

  // --- faces, pass 1: owners, the boxes of owned faces, and which vertices are shared -------------
  t0 = Clock::now();
  part.vertex_owner.assign(nv, kVertexUnused);
  std::vector<Box3> extent(nc);
  part.owned_faces.assign(nc, 0);
  struct Placed {
    uint32_t v[3];
    uint32_t owner;  // nc: dropped (no finite corner)
    bool nonfinite;  // a corner at a NaN/Inf vertex
    Box3 box;
  };
  std::vector<Placed> placed;
  auto place = [&](const uint32_t* tris, std::size_t n) {
    placed.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 12), [&](const auto& r) {
      uint32_t hint = 0;
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        Placed& q = placed[i];
        q.box = Box3();
        // A corner at a NaN/Inf vertex does not place the face: its finite corners do. The face
        // goes to the clusters like any other, and their clean removes it and fills the hole
        // (cleaning's doing, not a native hole), as in core.
        int finite_corners = 0;
        double c[3] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = weld(tris[3 * i + k]);
          q.v[k] = v;
          if (!finite(v)) continue;
          ++finite_corners;
          double p[3];
          mesh.position(v, p);
          q.box.add(p);
          for (int a = 0; a < 3; ++a) c[a] += p[a];
        }
        for (int a = 0; a < 3; ++a) c[a] /= std::max(1, finite_corners);
        q.nonfinite = finite_corners < 3;
        if (finite_corners > 0) hint = kd.cell_of(c, hint);
        q.owner = finite_corners > 0 ? hint : nc;
      }
    });
  };
  // A kept face: its owner's extent grows, and its vertices learn which clusters use them.
  auto claim = [&](const Placed& q) {
    extent[q.owner].add(q.box);
    ++part.owned_faces[q.owner];
    for (uint32_t v : q.v) {
      uint32_t& o = part.vertex_owner[v];
      if (o == kVertexUnused) o = q.owner;
      else if (o != q.owner) o = kVertexShared;
    }
  };
  UnionFind shells(nv);
  mesh.for_each_triangle_block([&](uint64_t, const uint32_t* tris, std::size_t n) {
    place(tris, n);
    for (std::size_t i = 0; i < n; ++i) {
      const Placed& q = placed[i];
      if (q.owner == nc) continue;
      shells.unite(q.v[0], q.v[1]);
      shells.unite(q.v[0], q.v[2]);
      claim(q);
    }
  }, kBlock);
  for (uint64_t v = 0; v < nv; ++v)
    st.shells += part.vertex_owner[v] != kVertexUnused && shells.find(static_cast<uint32_t>(v)) == v;
  // The largest component by area (ties: the lower root id), when only it is kept.
  uint32_t keep_root = kVertexUnused;
  if (opt.keep_largest_component && st.shells > 1) {
    std::unordered_map<uint32_t, std::pair<uint64_t, double>> comp;
    uint64_t placed_faces = 0;
    for (uint64_t f : part.owned_faces) placed_faces += f;
    const uint64_t sample_stride = std::max<uint64_t>(1, placed_faces / 200000);  // a sample is enough for a median
    std::vector<double> lengths;
    uint64_t seen = 0;
    mesh.for_each_triangle_block([&](uint64_t, const uint32_t* tris, std::size_t n) {
      place(tris, n);
      for (std::size_t i = 0; i < n; ++i) {
        const Placed& q = placed[i];
        if (q.owner == nc) continue;
        auto& e = comp[shells.find(q.v[0])];
        ++e.first;
        if (q.nonfinite) continue;  // no area
        double p[3][3];
        for (int k = 0; k < 3; ++k) mesh.position(q.v[k], p[k]);
        if (seen++ % sample_stride == 0)
          lengths.push_back(std::sqrt((p[0][0] - p[1][0]) * (p[0][0] - p[1][0]) + (p[0][1] - p[1][1]) * (p[0][1] - p[1][1]) +
                                      (p[0][2] - p[1][2]) * (p[0][2] - p[1][2])));
        const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
        const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
        const double x = u[1] * w[2] - u[2] * w[1], y = u[2] * w[0] - u[0] * w[2], z = u[0] * w[1] - u[1] * w[0];
        e.second += 0.5 * std::sqrt(x * x + y * y + z * z);
      }
    }, kBlock);
    for (const auto& [r, e] : comp)
      if (keep_root == kVertexUnused || e.second > comp[keep_root].second ||
          (e.second == comp[keep_root].second && r < keep_root))
        keep_root = r;
    // Close components join the largest (welds onto its boundary vertices), then the rest go.
    if (opt.join_tolerance_edges > 0 && !lengths.empty()) {
      std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
      st.median_edge_length = lengths[lengths.size() / 2];
      st.join_tolerance = opt.join_tolerance_edges * st.median_edge_length;
      std::vector<std::pair<double, uint32_t>> others;  // (area, root), largest first
      for (const auto& [r, e] : comp)
        if (r != keep_root) others.push_back({e.second, r});
      std::sort(others.begin(), others.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
      std::vector<uint32_t> candidates;  // largest first
      for (const auto& [a, r] : others) {
        if (st.join_candidate_faces + comp[r].first > opt.join_max_faces) {
          ++st.join_skipped_components;
          continue;
        }
        st.join_candidate_faces += comp[r].first;
        candidates.push_back(r);
      }
      const ComponentFaces faces = [&](const std::function<void(const uint32_t*, uint32_t)>& visit) {
        mesh.for_each_triangle_block([&](uint64_t, const uint32_t* tris, std::size_t n) {
          place(tris, n);
          for (std::size_t i = 0; i < n; ++i)
            if (placed[i].owner != nc && !placed[i].nonfinite) visit(placed[i].v, shells.find(placed[i].v[0]));
        }, kBlock);
      };
      const ComponentJoin join =
          join_close_components(faces, [&](uint32_t v, double* p) { mesh.position(v, p); }, keep_root, candidates,
                                st.join_tolerance, opt.join_max_boundary_vertices, st.join_skipped_components);
      if (!join.snaps.empty()) {
        weld = weld.then(join.snaps, nv);
        for (const auto& [v, to] : join.snaps) shells.unite(v, to);
        st.components_joined = join.joined.size();
        st.vertices_snapped = join.snaps.size();
      }
      for (uint32_t r : join.joined) comp.erase(r);
      const uint32_t old_root = keep_root;
      keep_root = shells.find(keep_root);
      if (keep_root != old_root) comp[keep_root] = comp[old_root], comp.erase(old_root);
    }
    for (const auto& [r, e] : comp)
      if (r != keep_root) st.dropped_components.push_back(e);
    std::sort(st.dropped_components.begin(), st.dropped_components.end(),
              [](const auto& a, const auto& b) { return a.second != b.second ? a.second > b.second : a.first > b.first; });
    // Owner states and extents only of what is kept.
    std::fill(part.vertex_owner.begin(), part.vertex_owner.end(), kVertexUnused);
    std::fill(part.owned_faces.begin(), part.owned_faces.end(), 0);
    std::fill(extent.begin(), extent.end(), Box3());
    mesh.for_each_triangle_block([&](uint64_t, const uint32_t* tris, std::size_t n) {
      place(tris, n);
      for (std::size_t i = 0; i < n; ++i) {
        const Placed& q = placed[i];
        if (q.owner == nc) continue;
        if (shells.find(q.v[0]) == keep_root) claim(q);
      }
    }, kBlock);
  }
  auto kept_face = [&](const Placed& q) { return keep_root == kVertexUnused || shells.find(q.v[0]) == keep_root; };
  part.cells->set_reach(extent);

  // --- faces, pass 2: records to the owner's chunk and ghosts to every cell reached ---------------
  const std::size_t per_cluster = std::max<std::size_t>(4096, opt.buffer_bytes / std::max<uint32_t>(1, nc));
  part.chunks = std::make_unique<ChunkStore>(folder, opt.name, nc, per_cluster);
  std::vector<std::vector<uint32_t>> reach;
  uint64_t kept = 0, at_nonfinite = 0;
  st.faces = mesh.for_each_triangle_block([&](uint64_t first, const uint32_t* tris, std::size_t n) {
    place(tris, n);
    reach.resize(n);
    if (nc > 1)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 12), [&](const auto& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          if (placed[i].owner != nc) kd.cells_reaching_owned(placed[i].box, placed[i].owner, reach[i]);
      });
    for (std::size_t i = 0; i < n; ++i) {
      const Placed& q = placed[i];
      at_nonfinite += q.nonfinite;
      if (q.owner == nc || !kept_face(q)) continue;
      const uint32_t face = static_cast<uint32_t>(first + i);
      FaceRecord rec{face, {q.v[0], q.v[1], q.v[2]}};
      part.chunks->append(q.owner, &rec, sizeof rec);
      ++kept;
      if (nc == 1) continue;
      rec.face = face | FaceRecord::kGhost;
      for (uint32_t c : reach[i])
        if (c != q.owner) {
          part.chunks->append(c, &rec, sizeof rec);
          ++st.ghost_records;
        }
    }
  }, kBlock);
  part.chunks->flush();
  shells = UnionFind(0);
  part.shared = VertexBits(nv);
  for (uint64_t v = 0; v < nv; ++v)
    if (part.vertex_owner[v] == kVertexShared) part.shared.set(v);
  if (!opt.keep_vertex_owner) std::vector<uint32_t>().swap(part.vertex_owner);
  st.triangles = kept;
  st.faces_at_nonfinite = at_nonfinite;
  if (st.faces.triangles >= FaceRecord::kGhost) throw std::length_error(mesh.path() + ": more than 2^31 triangles");
  st.seconds_faces = since(t0);
  return part;
}

}  // namespace gravifix
