#include "level_error.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "id_rank.hpp"
#include "mesh/spatial_order.hpp"
#include "mesh/surface_distance.hpp"
#include "stream/mapped_ply.hpp"
#include "vertex_bits.hpp"

namespace gravifix {

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Squared distance between the boxes [alo, ahi] and [blo, bhi] (0 when they overlap).
double box_distance2(const double* alo, const double* ahi, const double* blo, const double* bhi) {
  double d2 = 0;
  for (int c = 0; c < 3; ++c) {
    const double e = ahi[c] < blo[c] ? blo[c] - ahi[c] : (alo[c] > bhi[c] ? alo[c] - bhi[c] : 0.0);
    d2 += e * e;
  }
  return d2;
}

// A level's finite faces by the cell of their centroid (up to 32 cells along the longest side);
// per non-empty cell, in cell order: its faces (increasing), the box of their centroids and the
// largest of their bounds.
struct CentroidGrid {
  std::vector<uint32_t> start, faces;  // cell k's faces: faces[start[k] .. start[k + 1])
  std::vector<double> box;             // cell k: lo xyz, hi xyz
  std::vector<double> bound;

  CentroidGrid() = default;
  template <class Centroid>
  CentroidGrid(const IndexedMesh& m, const std::vector<double>& bounds, Centroid&& centroid) {
    const std::size_t nf = m.face_count();
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (std::size_t f = 0; f < nf; ++f) {
      if (!m.finite_face(f)) continue;  // no part of the level's surface
      double c[3];
      centroid(f, c);
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c[k]), hi[k] = std::max(hi[k], c[k]);
    }
    if (!(lo[0] <= hi[0])) return;
    const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    const double size = extent > 0 && std::isfinite(extent) ? extent / 32 : 1;
    // Any cell will do for a centroid the arithmetic cannot place (overflowed sums): the cell's
    // box is that of its centroids, so the tests stay exact.
    auto index = [&](double t, uint32_t cells) { return t >= 0 && t < cells ? static_cast<uint32_t>(t) : cells - 1; };
    uint32_t n[3];
    for (int k = 0; k < 3; ++k) n[k] = 1 + index((hi[k] - lo[k]) / size, 32);
    auto cell_of = [&](const double* c) {
      uint32_t i[3];
      for (int k = 0; k < 3; ++k) i[k] = index((c[k] - lo[k]) / size, n[k]);
      return (i[2] * n[1] + i[1]) * n[0] + i[0];
    };
    std::vector<uint32_t> count(std::size_t(n[0]) * n[1] * n[2] + 1, 0);
    for (std::size_t f = 0; f < nf; ++f) {
      if (!m.finite_face(f)) continue;
      double c[3];
      centroid(f, c);
      ++count[cell_of(c) + 1];
    }
    for (std::size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
    faces.resize(count.back());
    std::vector<uint32_t> at(count.begin(), count.end() - 1);
    for (std::size_t f = 0; f < nf; ++f) {
      if (!m.finite_face(f)) continue;
      double c[3];
      centroid(f, c);
      faces[at[cell_of(c)]++] = static_cast<uint32_t>(f);
    }
    start.push_back(0);
    for (std::size_t k = 0; k + 1 < count.size(); ++k) {
      if (count[k + 1] == count[k]) continue;
      double blo[3] = {INFINITY, INFINITY, INFINITY}, bhi[3] = {-INFINITY, -INFINITY, -INFINITY}, b = 0;
      for (uint32_t i = count[k]; i < count[k + 1]; ++i) {
        double c[3];
        centroid(faces[i], c);
        for (int j = 0; j < 3; ++j) blo[j] = std::min(blo[j], c[j]), bhi[j] = std::max(bhi[j], c[j]);
        b = std::max(b, bounds[faces[i]]);
      }
      box.insert(box.end(), blo, blo + 3);
      box.insert(box.end(), bhi, bhi + 3);
      bound.push_back(b);
      start.push_back(count[k + 1]);
    }
  }
};

// The centroid of face f of m.
void face_centroid(const IndexedMesh& m, std::size_t f, double c[3]) {
  for (int k = 0; k < 3; ++k)
    c[k] = (m.positions[3 * m.triangles[3 * f] + k] + m.positions[3 * m.triangles[3 * f + 1] + k] +
            m.positions[3 * m.triangles[3 * f + 2] + k]) / 3.0;
}

// One streamed pass over the clean file against every level; the steps in the order
// measure_level_errors runs them.
class LevelErrorPass {
 public:
  LevelErrorPass(const std::string& clean_path, const std::vector<const IndexedMesh*>& levels, const std::string& temp_dir,
                 uint64_t centroid_face_limit)
      : clean_(clean_path, temp_dir), levels_(levels), nl_(levels.size()), out_(nl_),
        centroids_(clean_.face_records() <= centroid_face_limit), sum_(nl_, 0.0), seen_(clean_.vertex_count()) {}
  void mark_kept(const std::vector<std::vector<uint32_t>>& clean_ids);
  void prepare();
  void stream(uint64_t block_faces);
  std::vector<LevelError> finish();

 private:
  // Level face centroids are computed where needed, not stored (24 B per face of the 1M level).
  void centroid(std::size_t l, std::size_t f, double c[3]) const { face_centroid(*levels_[l], f, c); }
  void distances_to_levels(const std::vector<double>& pts, const std::vector<uint32_t>& ids);
  IndexedMesh block_mesh(std::vector<uint32_t>& ids) const;
  void process_block();
  void search_centroids(std::size_t l, const SurfaceIndex& block_index, const double* blo, const double* bhi);

  MappedPly clean_;
  const std::vector<const IndexedMesh*>& levels_;
  const std::size_t nl_;
  std::vector<LevelError> out_;
  const bool centroids_;                      // clean face centroids are samples too
  std::vector<std::vector<double>> best_;     // per level face: running minimum distance to the clean surface
  std::vector<CentroidGrid> grid_;
  std::vector<std::unique_ptr<SurfaceIndex>> index_;
  std::vector<double> radius_;                // per level: the first search radius
  std::vector<double> sum_;                   // per level: the clean samples' distances
  VertexBits seen_;                           // clean vertices already sampled
  std::vector<VertexBits> kept_;              // per level (or none): clean vertices it keeps, at distance 0
  double lo_[3] = {INFINITY, INFINITY, INFINITY}, hi_[3] = {-INFINITY, -INFINITY, -INFINITY};
  uint64_t samples_ = 0;
  std::vector<uint32_t> block_;               // the current block's corners (clean ids)
  // The current block's samples (xyz), their clean vertex (UINT32_MAX for a centroid) and, per
  // level, their distances: kept from block to block, so their pages are faulted in once.
  std::vector<double> pts_;
  std::vector<uint32_t> pt_ids_;
  std::vector<std::vector<double>> dist_;
};

void LevelErrorPass::prepare() {
  // Each centroid's running minimum starts at its distance to its nearest corner: the corners are
  // clean vertices (see the header), so no point of the clean surface is farther than that, and
  // only blocks whose box comes closer are searched (starting at infinity, every centroid was
  // searched in the first block and again in most of the others).
  best_.resize(nl_);
  for (std::size_t l = 0; l < nl_; ++l) {
    const IndexedMesh& m = *levels_[l];
    best_[l].assign(m.face_count(), std::numeric_limits<double>::infinity());
    for (std::size_t f = 0; f < m.face_count(); ++f) {
      if (!m.finite_face(f)) continue;
      double c[3];
      centroid(l, f, c);
      double d2 = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        const double* p = &m.positions[3 * std::size_t(m.triangles[3 * f + k])];
        d2 = std::min(d2, (c[0] - p[0]) * (c[0] - p[0]) + (c[1] - p[1]) * (c[1] - p[1]) + (c[2] - p[2]) * (c[2] - p[2]));
      }
      best_[l][f] = std::sqrt(d2);
    }
  }
  // Each level's faces bucketed by centroid in a coarse grid, each cell with its centroids' box
  // and their largest starting minimum: a block visits only the cells that could hold a centroid
  // closer to it than that centroid's minimum (minimums only fall, so the starting one stays a
  // bound), instead of testing every centroid of every level against every block.
  grid_.resize(nl_);
  for (std::size_t l = 0; l < nl_; ++l)
    grid_[l] = CentroidGrid(*levels_[l], best_[l], [&](std::size_t f, double* c) { centroid(l, f, c); });
  for (std::size_t l = 0; l < nl_; ++l) {
    const auto t0 = std::chrono::steady_clock::now();
    index_.push_back(std::make_unique<SurfaceIndex>(*levels_[l]));
    out_[l].seconds += since(t0);
  }
  // A first search radius per level (twice its mean edge length, from a sample of faces): almost
  // every clean sample lies closer than that to the level, and a bounded search visits far fewer
  // BVH nodes; the few points with nothing inside it are searched again without a bound (exact).
  radius_.assign(nl_, 0.0);
  for (std::size_t l = 0; l < nl_; ++l) {
    const IndexedMesh& m = *levels_[l];
    double sum = 0;
    uint64_t n = 0;
    for (std::size_t f = 0; f < m.face_count(); f += 1 + m.face_count() / 4096, ++n) {
      const double* a = &m.positions[3 * std::size_t(m.triangles[3 * f])];
      const double* b = &m.positions[3 * std::size_t(m.triangles[3 * f + 1])];
      sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    }
    radius_[l] = n ? 2 * sum / double(n) : 0;
  }
}

// The clean vertices each level keeps: a level vertex on the level's surface at exactly its clean
// vertex's position is a point of both surfaces.
void LevelErrorPass::mark_kept(const std::vector<std::vector<uint32_t>>& clean_ids) {
  if (clean_ids.size() != nl_) return;
  kept_.assign(nl_, VertexBits(clean_.vertex_count()));
  for (std::size_t l = 0; l < nl_; ++l) {
    const IndexedMesh& m = *levels_[l];
    if (clean_ids[l].size() != m.vertex_count()) continue;
    const std::vector<uint8_t> used = surface_vertices(m);
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
      if (v % (std::size_t(1) << 20) == 0) clean_.release_pages();  // the resident set: about 1M reads' pages
      const uint32_t id = clean_ids[l][v];
      if (!used[v] || id >= clean_.vertex_count()) continue;
      double p[3];
      clean_.position(id, p);
      if (std::equal(p, p + 3, &m.positions[3 * v])) kept_[l].set(id);
    }
  }
  clean_.release_pages();
}

// Each sample's distance to every level (`ids`: the clean vertex of each, UINT32_MAX for a
// centroid), each level's searches timed apart. The samples are walked along a space-filling
// curve, sorted once for all levels; a search within the level's first radius that finds nothing
// is made again without a bound, so each distance is the exact minimum.
void LevelErrorPass::distances_to_levels(const std::vector<double>& pts, const std::vector<uint32_t>& ids) {
  const std::size_t n = pts.size() / 3;
  dist_.resize(nl_);
  const std::vector<uint32_t> order = spatial_vertex_order(pts.data(), n, nullptr);
  for (std::size_t l = 0; l < nl_; ++l) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double>& d = dist_[l];
    d.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
      uint32_t hint = UINT32_MAX;
      for (std::size_t at = r.begin(); at < r.end(); ++at) {
        const std::size_t i = order[at];
        if (!kept_.empty() && ids[i] != UINT32_MAX && kept_[l][ids[i]]) {
          d[i] = 0;
          continue;
        }
        double x = index_[l]->distance(&pts[3 * i], hint, radius_[l] > 0 ? radius_[l] : INFINITY);
        if (!std::isfinite(x)) x = index_[l]->distance(&pts[3 * i], hint);
        d[i] = x;
      }
    });
    out_[l].seconds += since(t0);
  }
}

// The block as a small mesh, its vertices in increasing clean id (`ids`: their clean ids); only
// its faces with three finite corners (as in compare_surfaces, the others are no surface).
IndexedMesh LevelErrorPass::block_mesh(std::vector<uint32_t>& ids) const {
  const auto [mn, mx] = std::minmax_element(block_.begin(), block_.end());
  IdRank rank(*mn, *mx);
  for (uint32_t v : block_) rank.mark(v);
  rank.finish();
  ids = rank.ids();
  IndexedMesh B;
  B.triangles.resize(block_.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, block_.size(), 16384), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) B.triangles[i] = rank(block_[i]);
  });
  // The positions in runs of ids spanning at most 2^20 ids, the mapped pages given back before
  // each (the resident set stays one run's pages), each run read on all cores.
  B.positions.resize(3 * ids.size());
  for (std::size_t begin = 0, end = 0; begin < ids.size(); begin = end) {
    clean_.release_pages();
    const std::size_t stop = std::size_t(ids[begin]) + (std::size_t(1) << 20);
    end = std::size_t(std::lower_bound(ids.begin() + std::ptrdiff_t(begin), ids.end(), stop) - ids.begin());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) clean_.position(ids[i], &B.positions[3 * i]);
    });
  }
  std::size_t kept = 0;
  for (std::size_t f = 0; f < B.face_count(); ++f)
    if (B.finite_face(f)) std::copy_n(&B.triangles[3 * f], 3, &B.triangles[3 * kept++]);
  B.triangles.resize(3 * kept);
  return B;
}

// Level centroids against the block, only where the block could be closer.
void LevelErrorPass::search_centroids(std::size_t l, const SurfaceIndex& block_index, const double* blo,
                                      const double* bhi) {
  std::vector<double> q, limit;
  std::vector<std::size_t> which;
  const CentroidGrid& g = grid_[l];
  for (std::size_t k = 0; k + 1 < g.start.size(); ++k) {
    if (box_distance2(&g.box[6 * k], &g.box[6 * k + 3], blo, bhi) >= g.bound[k] * g.bound[k]) continue;
    for (uint32_t i = g.start[k]; i < g.start[k + 1]; ++i) {
      const uint32_t f = g.faces[i];
      double x3[3];
      centroid(l, f, x3);
      if (box_distance2(x3, x3, blo, bhi) < best_[l][f] * best_[l][f]) {
        q.insert(q.end(), x3, x3 + 3);
        limit.push_back(best_[l][f]);
        which.push_back(f);
      }
    }
  }
  if (q.empty()) return;
  const std::vector<double> d = block_index.distances(q, &limit);
  for (std::size_t i = 0; i < which.size(); ++i) best_[l][which[i]] = std::min(best_[l][which[i]], d[i]);
}

void LevelErrorPass::process_block() {
  if (block_.empty()) return;
  std::vector<uint32_t> ids;
  const IndexedMesh B = block_mesh(ids);
  // Only the vertices of surface faces are samples and count for the box.
  const std::vector<uint8_t> used = surface_vertices(B);
  double blo[3] = {INFINITY, INFINITY, INFINITY}, bhi[3] = {-INFINITY, -INFINITY, -INFINITY};
  // Samples of the clean mesh: vertices seen here first, and the block's face centroids.
  std::vector<double>& pts = pts_;
  std::vector<uint32_t>& pt_ids = pt_ids_;
  pts.clear(), pt_ids.clear();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (!used[i]) continue;
    for (int c = 0; c < 3; ++c) blo[c] = std::min(blo[c], B.positions[3 * i + c]), bhi[c] = std::max(bhi[c], B.positions[3 * i + c]);
    if (!seen_[ids[i]]) {
      seen_.set(ids[i]);
      pts.insert(pts.end(), &B.positions[3 * i], &B.positions[3 * i] + 3);
      pt_ids.push_back(ids[i]);
    }
  }
  for (int c = 0; c < 3; ++c) lo_[c] = std::min(lo_[c], blo[c]), hi_[c] = std::max(hi_[c], bhi[c]);
  block_.clear();
  if (B.face_count() == 0) return;
  if (centroids_)
    for (std::size_t f = 0; f < B.face_count(); ++f) {
      double c[3];
      face_centroid(B, f, c);
      pts.insert(pts.end(), c, c + 3);
    }
  pt_ids.resize(pts.size() / 3, UINT32_MAX);
  samples_ += pts.size() / 3;
  const SurfaceIndex block_index(B);
  distances_to_levels(pts, pt_ids);
  for (std::size_t l = 0; l < nl_; ++l) {
    for (double d : dist_[l]) {  // summed in the samples' order, whatever order they were searched in
      out_[l].max = std::max(out_[l].max, d);
      sum_[l] += d;
    }
    const auto t0 = std::chrono::steady_clock::now();
    search_centroids(l, block_index, blo, bhi);
    out_[l].seconds += since(t0);
  }
}

void LevelErrorPass::stream(uint64_t block_faces) {
  clean_.for_each_triangle_block([&](uint64_t, const uint32_t* t, std::size_t n) {
    block_.insert(block_.end(), t, t + 3 * n);
    if (block_.size() >= 3 * block_faces) process_block();
  }, 1 << 18);
  process_block();
  clean_.release_pages();
}

std::vector<LevelError> LevelErrorPass::finish() {
  const double diag = std::sqrt((hi_[0] - lo_[0]) * (hi_[0] - lo_[0]) + (hi_[1] - lo_[1]) * (hi_[1] - lo_[1]) +
                                (hi_[2] - lo_[2]) * (hi_[2] - lo_[2]));
  for (std::size_t l = 0; l < nl_; ++l) {
    LevelError& e = out_[l];
    e.diagonal = diag;
    e.clean_samples = samples_;
    e.centroids_sampled = centroids_;
    e.mean_clean_to_level = samples_ ? sum_[l] / double(samples_) : 0;
    double s = 0, m = 0;
    uint64_t faces = 0;
    for (std::size_t f = 0; f < best_[l].size(); ++f)
      if (levels_[l]->finite_face(f)) s += best_[l][f], m = std::max(m, best_[l][f]), ++faces;
    e.max = std::max(e.max, m);
    // The level's surface vertices are clean vertices: samples at distance 0.
    const std::vector<uint8_t> used = surface_vertices(*levels_[l]);
    e.level_samples = uint64_t(std::count(used.begin(), used.end(), uint8_t(1))) + faces;
    e.mean_level_to_clean = e.level_samples ? s / double(e.level_samples) : 0;
  }
  return out_;
}

}  // namespace

std::vector<LevelError> measure_level_errors(const std::string& clean_path, const std::vector<const IndexedMesh*>& levels,
                                             const std::string& temp_dir, uint64_t block_faces,
                                             uint64_t centroid_face_limit,
                                             const std::vector<std::vector<uint32_t>>* clean_ids) {
  LevelErrorPass pass(clean_path, levels, temp_dir, centroid_face_limit);
  if (clean_ids) pass.mark_kept(*clean_ids);
  pass.prepare();
  pass.stream(block_faces);
  return pass.finish();
}

}  // namespace gravifix
