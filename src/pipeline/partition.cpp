#include "partition.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>
#include <unordered_map>

#include "component_join.hpp"
#include "concurrent_union_find.hpp"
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

// A face as placed: welded corners, its owner (the cell of its finite corners' centroid).
struct Placed {
  uint32_t v[3];
  uint32_t owner;  // the cell count: dropped (no finite corner)
  bool nonfinite;  // a corner at a NaN/Inf vertex
  Box3 box;
};

// The partition's passes over the mapped input, in the order partition_mesh runs them; what one
// pass learns (finite flags, welds, owners, shells) is state the next ones read.
class Partitioner {
 public:
  Partitioner(const MappedPly& mesh, const PartitionOptions& opt) : mesh_(mesh), opt_(opt), nv_(mesh.vertex_count()) {
    part_.stats.vertices = nv_;
  }
  Partition run(const std::string& folder);

 private:
  void scan_vertices();
  void weld_vertices();
  std::vector<std::pair<uint32_t, uint32_t>> weld_cell(const std::vector<uint32_t>& ids, uint64_t begin, uint64_t end) const;
  void place(const uint32_t* tris, std::size_t n);
  template <class Keep>
  void claim_faces(const Keep& keep);
  void place_faces();
  void keep_largest_component();
  using Components = std::unordered_map<uint32_t, std::pair<uint64_t, double>>;  // root -> (faces, area)
  std::vector<double> measure_components(Components& comp);
  void join_close_components(Components& comp, std::vector<double>& lengths);
  void write_records(const std::string& folder);
  void append_block(uint64_t first, std::size_t n, const std::vector<std::vector<uint32_t>>& reach, uint64_t& kept_faces);
  bool finite(uint64_t v) const { return !nonfinite_[v]; }
  bool kept(const Placed& q) { return keep_root_ == kVertexUnused || shells_.find(q.v[0]) == keep_root_; }
  template <class Body>
  void for_vertex_slices(const Body& body) const;
  template <class Fn>
  void for_each_placed(Fn&& fn);

  const MappedPly& mesh_;
  const PartitionOptions& opt_;
  const uint64_t nv_;
  Partition part_;
  uint32_t nc_ = 1;
  VertexBits nonfinite_;
  WeldMap weld_;  // identity when not welding
  std::vector<Box3> extent_;  // per cell: the boxes of the faces it owns
  std::vector<Placed> placed_;
  ConcurrentUnionFind shells_;
  uint32_t keep_root_ = kVertexUnused;  // the component kept (kVertexUnused: all)
};

// Vertex passes go in slices of 1M vertices, each slice's pages given back after it.
template <class Body>
void Partitioner::for_vertex_slices(const Body& body) const {
  for (uint64_t a = 0; a < nv_; a += kVertexSlice) {
    tbb::parallel_for(tbb::blocked_range<uint64_t>(a, std::min(nv_, a + kVertexSlice), 1 << 16), body);
    mesh_.release_pages();
  }
}

// Every face with a finite corner, placed, block by block in file order.
template <class Fn>
void Partitioner::for_each_placed(Fn&& fn) {
  mesh_.for_each_triangle_block([&](uint64_t, const uint32_t* tris, std::size_t n) {
    place(tris, n);
    for (std::size_t i = 0; i < n; ++i)
      if (placed_[i].owner != nc_) fn(placed_[i]);
  }, kBlock);
}

// Finite flags, bounds, and a sample of the positions for the kd splits.
void Partitioner::scan_vertices() {
  std::mutex merge;
  Box3 bounds;
  std::vector<uint64_t> nonfinite_ids;
  for_vertex_slices([&](const tbb::blocked_range<uint64_t>& r) {
    Box3 b;
    std::vector<uint64_t> bad;
    for (uint64_t v = r.begin(); v < r.end(); ++v) {
      double p[3];
      mesh_.position(v, p);
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) b.add(p);
      else bad.push_back(v);
    }
    std::lock_guard<std::mutex> lock(merge);
    bounds.add(b);
    nonfinite_ids.insert(nonfinite_ids.end(), bad.begin(), bad.end());
  });
  nonfinite_ = VertexBits(nv_);
  for (uint64_t v : nonfinite_ids) nonfinite_.set(v);
  part_.stats.nonfinite_vertices = nonfinite_ids.size();
  std::vector<uint64_t>().swap(nonfinite_ids);
  part_.bounds = bounds;
  const uint64_t stride = std::max<uint64_t>(1, nv_ / 1000000);
  std::vector<double> sample;
  for (uint64_t v = 0, next_release = kVertexSlice; v < nv_; v += stride) {
    if (v >= next_release) mesh_.release_pages(), next_release += kVertexSlice;
    if (finite(v)) {
      double p[3];
      mesh_.position(v, p);
      sample.insert(sample.end(), p, p + 3);
    }
  }
  part_.cells = std::make_unique<KdCells>(std::move(sample), std::clamp<uint32_t>(opt_.clusters, 1, kMaxCells), bounds);
  nc_ = part_.cells->cell_count();
  mesh_.release_pages();
}

// The welds among one cell's vertices ids[begin, end): sorted by value (-0.0 == +0.0), ties by
// id, so each group of identical coordinates maps to its lowest id.
std::vector<std::pair<uint32_t, uint32_t>> Partitioner::weld_cell(const std::vector<uint32_t>& ids, uint64_t begin,
                                                                  uint64_t end) const {
  struct Key {
    double p[3];
    uint32_t v;
  };
  std::vector<Key> keys(end - begin);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    keys[i].v = ids[begin + i];
    mesh_.position(keys[i].v, keys[i].p);
  }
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
  return found;
}

// Identical coordinates are in the same cell: each cell's vertices are sorted there.
void Partitioner::weld_vertices() {
  static_assert(kMaxCells <= 65536, "cell ids are 16-bit here");
  const KdCells& kd = *part_.cells;
  std::vector<uint16_t> cell(nv_);
  for_vertex_slices([&](const tbb::blocked_range<uint64_t>& r) {
    uint32_t hint = 0;
    for (uint64_t v = r.begin(); v < r.end(); ++v) {
      double p[3];
      mesh_.position(v, p);
      if (finite(v)) hint = kd.cell_of(p, hint);
      cell[v] = finite(v) ? static_cast<uint16_t>(hint) : 0;
    }
  });
  std::vector<uint64_t> start(nc_ + 1, 0);
  for (uint64_t v = 0; v < nv_; ++v)
    if (finite(v)) ++start[cell[v] + 1];
  for (uint32_t c = 0; c < nc_; ++c) start[c + 1] += start[c];
  std::vector<uint32_t> ids(start[nc_]);
  {
    std::vector<uint64_t> fill(start.begin(), start.end() - 1);
    for (uint64_t v = 0; v < nv_; ++v)
      if (finite(v)) ids[fill[cell[v]]++] = static_cast<uint32_t>(v);
  }
  std::vector<uint16_t>().swap(cell);
  mesh_.release_pages();
  std::mutex merge;
  std::vector<std::pair<uint32_t, uint32_t>> welded;
  tbb::parallel_for(uint32_t(0), nc_, [&](uint32_t c) {
    const std::vector<std::pair<uint32_t, uint32_t>> found = weld_cell(ids, start[c], start[c + 1]);
    mesh_.release_pages();  // the cell's vertices lie all over the file
    std::lock_guard<std::mutex> lock(merge);
    welded.insert(welded.end(), found.begin(), found.end());
  });
  part_.stats.vertices_welded = welded.size();
  weld_ = WeldMap(nv_, std::move(welded));
  mesh_.release_pages();
}

void Partitioner::place(const uint32_t* tris, std::size_t n) {
  const KdCells& kd = *part_.cells;
  placed_.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 12), [&](const auto& r) {
    uint32_t hint = 0;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      Placed& q = placed_[i];
      q.box = Box3();
      // A corner at a NaN/Inf vertex does not place the face: its finite corners do. The face
      // goes to the clusters like any other, and their clean removes it and fills the hole
      // (cleaning's doing, not a native hole), as in core.
      int finite_corners = 0;
      double c[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = weld_(tris[3 * i + k]);
        q.v[k] = v;
        if (!finite(v)) continue;
        ++finite_corners;
        double p[3];
        mesh_.position(v, p);
        q.box.add(p);
        for (int a = 0; a < 3; ++a) c[a] += p[a];
      }
      for (int a = 0; a < 3; ++a) c[a] /= std::max(1, finite_corners);
      q.nonfinite = finite_corners < 3;
      if (finite_corners > 0) hint = kd.cell_of(c, hint);
      q.owner = finite_corners > 0 ? hint : nc_;
    }
  });
}

// The faces `keep` accepts are claimed: their owners' extents grow, and their vertices learn
// which clusters use them. Each block's faces in parallel: a vertex's state ends the same whatever
// the order (shared once two owners met it), as do the extents (min and max) and the counts.
template <class Keep>
void Partitioner::claim_faces(const Keep& keep) {
  extent_.assign(nc_, Box3());
  part_.owned_faces.assign(nc_, 0);
  struct Claims {
    std::vector<Box3> extent;
    std::vector<uint64_t> owned;
  };
  tbb::enumerable_thread_specific<Claims> local([&] { return Claims{std::vector<Box3>(nc_), std::vector<uint64_t>(nc_, 0)}; });
  uint32_t* owner = part_.vertex_owner.data();
  mesh_.for_each_triangle_block([&](uint64_t, const uint32_t* tris, std::size_t n) {
    place(tris, n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 12), [&](const auto& r) {
      Claims& mine = local.local();
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const Placed& q = placed_[i];
        if (q.owner == nc_ || !keep(q)) continue;
        mine.extent[q.owner].add(q.box);
        ++mine.owned[q.owner];
        for (uint32_t v : q.v) {
          std::atomic_ref<uint32_t> o(owner[v]);
          uint32_t seen = o.load(std::memory_order_relaxed);
          while (seen != q.owner && seen != kVertexShared &&
                 !o.compare_exchange_weak(seen, seen == kVertexUnused ? q.owner : kVertexShared, std::memory_order_relaxed)) {
          }
        }
      }
    });
  }, kBlock);
  for (const Claims& c : local)
    for (uint32_t k = 0; k < nc_; ++k) extent_[k].add(c.extent[k]), part_.owned_faces[k] += c.owned[k];
}

// Faces, pass 1: owners, the boxes of owned faces, which vertices are shared, and the shells.
void Partitioner::place_faces() {
  part_.vertex_owner.assign(nv_, kVertexUnused);
  shells_ = ConcurrentUnionFind(nv_);
  claim_faces([&](const Placed& q) {
    shells_.unite(q.v[0], q.v[1]);
    shells_.unite(q.v[0], q.v[2]);
    return true;
  });
  part_.stats.shells = tbb::parallel_reduce(
      tbb::blocked_range<uint64_t>(0, nv_, 1 << 16), uint64_t(0),
      [&](const tbb::blocked_range<uint64_t>& r, uint64_t n) {
        for (uint64_t v = r.begin(); v < r.end(); ++v)
          n += part_.vertex_owner[v] != kVertexUnused && shells_.find(static_cast<uint32_t>(v)) == v;
        return n;
      },
      std::plus<uint64_t>());
}

// Faces and area per shell, and a sample of edge lengths for the median.
std::vector<double> Partitioner::measure_components(Components& comp) {
  uint64_t placed_faces = 0;
  for (uint64_t f : part_.owned_faces) placed_faces += f;
  const uint64_t sample_stride = std::max<uint64_t>(1, placed_faces / 200000);  // a sample is enough for a median
  std::vector<double> lengths;
  uint64_t seen = 0;
  for_each_placed([&](const Placed& q) {
    auto& e = comp[shells_.find(q.v[0])];
    ++e.first;
    if (q.nonfinite) return;  // no area
    double p[3][3];
    for (int k = 0; k < 3; ++k) mesh_.position(q.v[k], p[k]);
    if (seen++ % sample_stride == 0)
      lengths.push_back(std::sqrt((p[0][0] - p[1][0]) * (p[0][0] - p[1][0]) + (p[0][1] - p[1][1]) * (p[0][1] - p[1][1]) +
                                  (p[0][2] - p[1][2]) * (p[0][2] - p[1][2])));
    const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double x = u[1] * w[2] - u[2] * w[1], y = u[2] * w[0] - u[0] * w[2], z = u[0] * w[1] - u[1] * w[0];
    e.second += 0.5 * std::sqrt(x * x + y * y + z * z);
  });
  return lengths;
}

// Close components join the largest (welds onto its boundary vertices): clean's rule, the other
// components looked at largest first while their faces add up to at most join_max_faces.
void Partitioner::join_close_components(Components& comp, std::vector<double>& lengths) {
  PartitionStats& st = part_.stats;
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  st.median_edge_length = lengths[lengths.size() / 2];
  st.join_tolerance = opt_.join_tolerance_edges * st.median_edge_length;
  std::vector<std::pair<double, uint32_t>> others;  // (area, root), largest first
  for (const auto& [r, e] : comp)
    if (r != keep_root_) others.push_back({e.second, r});
  std::sort(others.begin(), others.end(), [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  std::vector<uint32_t> candidates;  // largest first
  for (const auto& [a, r] : others) {
    if (st.join_candidate_faces + comp[r].first > opt_.join_max_faces) {
      ++st.join_skipped_components;
      continue;
    }
    st.join_candidate_faces += comp[r].first;
    candidates.push_back(r);
  }
  const ComponentFaces faces = [&](const std::function<void(const uint32_t*, uint32_t)>& visit) {
    for_each_placed([&](const Placed& q) {
      if (!q.nonfinite) visit(q.v, shells_.find(q.v[0]));
    });
  };
  const ComponentJoin join =
      gravifix::join_close_components(faces, [&](uint32_t v, double* p) { mesh_.position(v, p); }, keep_root_, candidates,
                                      st.join_tolerance, opt_.join_max_boundary_vertices, st.join_skipped_components);
  if (!join.snaps.empty()) {
    weld_ = weld_.then(join.snaps, nv_);
    for (const auto& [v, to] : join.snaps) shells_.unite(v, to);
    st.components_joined = join.joined.size();
    st.vertices_snapped = join.snaps.size();
  }
  for (uint32_t r : join.joined) comp.erase(r);
  const uint32_t old_root = keep_root_;
  keep_root_ = shells_.find(keep_root_);
  if (keep_root_ != old_root) comp[keep_root_] = comp[old_root], comp.erase(old_root);
}

// The largest component by area (ties: the lower root id), after joining the close ones to it;
// the others are listed and their faces no longer claimed.
void Partitioner::keep_largest_component() {
  Components comp;
  std::vector<double> lengths = measure_components(comp);
  for (const auto& [r, e] : comp)
    if (keep_root_ == kVertexUnused || e.second > comp[keep_root_].second ||
        (e.second == comp[keep_root_].second && r < keep_root_))
      keep_root_ = r;
  if (opt_.join_tolerance_edges > 0 && !lengths.empty()) join_close_components(comp, lengths);
  PartitionStats& st = part_.stats;
  for (const auto& [r, e] : comp)
    if (r != keep_root_) st.dropped_components.push_back(e);
  std::sort(st.dropped_components.begin(), st.dropped_components.end(),
            [](const auto& a, const auto& b) { return a.second != b.second ? a.second > b.second : a.first > b.first; });
  // Owner states and extents only of what is kept.
  std::fill(part_.vertex_owner.begin(), part_.vertex_owner.end(), kVertexUnused);
  claim_faces([&](const Placed& q) { return shells_.find(q.v[0]) == keep_root_; });
}

// One block's records (placed_, reach) to the chunks: per cluster its owned faces and its ghosts,
// in face order. Ranges of the block are counted, then filled, in parallel; each cluster's records
// are then appended at once.
void Partitioner::append_block(uint64_t first, std::size_t n, const std::vector<std::vector<uint32_t>>& reach,
                               uint64_t& kept_faces) {
  constexpr std::size_t kRange = std::size_t(1) << 13;
  const std::size_t ranges = (n + kRange - 1) / kRange;
  auto records = [&](std::size_t i, auto&& emit) {  // emit(cluster, record)
    const Placed& q = placed_[i];
    if (q.owner == nc_ || !kept(q)) return;
    FaceRecord rec{static_cast<uint32_t>(first + i), {q.v[0], q.v[1], q.v[2]}};
    emit(q.owner, rec);
    if (nc_ == 1) return;
    rec.face |= FaceRecord::kGhost;
    for (uint32_t c : reach[i])
      if (c != q.owner) emit(c, rec);
  };
  auto for_ranges = [&](auto&& body) {  // body(range, begin, end)
    tbb::parallel_for(std::size_t(0), ranges, [&](std::size_t r) { body(r, r * kRange, std::min(n, (r + 1) * kRange)); });
  };
  std::vector<uint64_t> at(ranges * nc_, 0);  // [range][cluster]: its count, then where its records go
  std::vector<uint64_t> owned(ranges, 0);
  for_ranges([&](std::size_t r, std::size_t a, std::size_t b) {
    for (std::size_t i = a; i < b; ++i)
      records(i, [&](uint32_t c, const FaceRecord& rec) {
        ++at[r * nc_ + c];
        owned[r] += !rec.ghost();
      });
  });
  std::vector<uint64_t> start(nc_ + 1, 0);  // cluster-major
  for (uint32_t c = 0; c < nc_; ++c) {
    start[c + 1] = start[c];
    for (std::size_t r = 0; r < ranges; ++r) {
      const uint64_t k = at[r * nc_ + c];
      at[r * nc_ + c] = start[c + 1];
      start[c + 1] += k;
    }
  }
  std::vector<FaceRecord> recs(start[nc_]);
  for_ranges([&](std::size_t r, std::size_t a, std::size_t b) {
    uint64_t* next = &at[r * nc_];
    for (std::size_t i = a; i < b; ++i) records(i, [&](uint32_t c, const FaceRecord& rec) { recs[next[c]++] = rec; });
  });
  // Appended on this thread: the chunk buffers grown from worker threads would spread over their
  // heaps (a higher resident set for the same bytes).
  for (uint32_t c = 0; c < nc_; ++c)
    if (start[c + 1] > start[c]) part_.chunks->append(c, &recs[start[c]], (start[c + 1] - start[c]) * sizeof(FaceRecord));
  uint64_t block_owned = 0;
  for (uint64_t k : owned) block_owned += k;
  kept_faces += block_owned;
  part_.stats.ghost_records += recs.size() - block_owned;
}

// Faces, pass 2: records to the owner's chunk and ghosts to every cell reached.
void Partitioner::write_records(const std::string& folder) {
  PartitionStats& st = part_.stats;
  const KdCells& kd = *part_.cells;
  const std::size_t per_cluster = std::max<std::size_t>(4096, opt_.buffer_bytes / std::max<uint32_t>(1, nc_));
  part_.chunks = std::make_unique<ChunkStore>(folder, opt_.name, nc_, per_cluster);
  std::vector<std::vector<uint32_t>> reach;
  uint64_t kept_faces = 0, at_nonfinite = 0;
  st.faces = mesh_.for_each_triangle_block([&](uint64_t first, const uint32_t* tris, std::size_t n) {
    place(tris, n);
    reach.resize(n);
    if (nc_ > 1)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 12), [&](const auto& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          if (placed_[i].owner != nc_) kd.cells_reaching_owned(placed_[i].box, placed_[i].owner, reach[i]);
      });
    for (std::size_t i = 0; i < n; ++i) at_nonfinite += placed_[i].nonfinite;
    append_block(first, n, reach, kept_faces);
  }, kBlock);
  part_.chunks->flush();
  st.triangles = kept_faces;
  st.faces_at_nonfinite = at_nonfinite;
}

Partition Partitioner::run(const std::string& folder) {
  PartitionStats& st = part_.stats;
  auto t0 = Clock::now();
  scan_vertices();
  st.seconds_vertices = since(t0);
  t0 = Clock::now();
  if (opt_.weld && nv_ > 0) weld_vertices();
  st.seconds_weld = since(t0);
  t0 = Clock::now();
  place_faces();
  if (opt_.keep_largest_component && st.shells > 1) keep_largest_component();
  part_.cells->set_reach(extent_);
  write_records(folder);
  shells_ = ConcurrentUnionFind();
  part_.shared = VertexBits(nv_);
  tbb::parallel_for(tbb::blocked_range<uint64_t>(0, nv_, 1 << 16), [&](const tbb::blocked_range<uint64_t>& r) {
    for (uint64_t v = r.begin(); v < r.end(); ++v)
      if (part_.vertex_owner[v] == kVertexShared) part_.shared.set_atomic(v);
  });
  if (!opt_.keep_vertex_owner) std::vector<uint32_t>().swap(part_.vertex_owner);
  if (st.faces.triangles >= FaceRecord::kGhost) throw std::length_error(mesh_.path() + ": more than 2^31 triangles");
  st.seconds_faces = since(t0);
  return std::move(part_);
}

}  // namespace

Partition partition_mesh(const MappedPly& mesh, const PartitionOptions& opt, const std::string& folder) {
  return Partitioner(mesh, opt).run(folder);
}

}  // namespace gravifix
