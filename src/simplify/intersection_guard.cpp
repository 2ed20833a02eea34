#include "intersection_guard.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mesh/triangle_intersection.hpp"

namespace gravifix {
namespace {

constexpr int32_t kCellLimit = 1 << 20;  // cells per axis either side of the origin (21-bit keys)

}  // namespace

// A coordinate's cell, clamped to the key range (a face far outside it shares the border cells,
// which only costs tests).
int32_t IntersectionGuard::cell_at(double c, int k) const {
  const double i = std::floor((c - origin_[k]) * inv_cell_);
  if (!(i > -kCellLimit)) return -kCellLimit;  // NaN too
  return i < kCellLimit - 1 ? static_cast<int32_t>(i) : kCellLimit - 1;
}

uint64_t IntersectionGuard::key(int32_t x, int32_t y, int32_t z) {
  auto k = [](int32_t c) { return uint64_t(std::clamp(c, -kCellLimit, kCellLimit - 1) + kCellLimit); };
  return k(x) << 42 | k(y) << 21 | k(z);
}

void IntersectionGuard::build(const double* X, const uint32_t* T, const uint8_t* face_alive, uint32_t face_count,
                              const uint8_t* watch) {
  X_ = X;
  T_ = T;
  face_alive_ = face_alive;
  watched_count_ = 0;
  list_.clear();
  for (uint32_t f = 0; f < face_count; ++f)
    if (watch[f] && face_alive[f]) list_.push_back(f);
  if (list_.empty()) return;
  watched_.assign(face_count, 0);
  for (const uint32_t f : list_) watched_[f] = 1;
  watched_count_ = list_.size();
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) origin_[k] = inf;
  for (const uint32_t f : list_)
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) origin_[k] = std::min(origin_[k], X[3 * std::size_t(T[3 * std::size_t(f) + i]) + k]);
  seen_.assign(face_count, 0u);
  rebuild();
}

void IntersectionGuard::box_of(const uint32_t* t, double* lo, double* hi) const {
  for (int k = 0; k < 3; ++k) {
    const double a = X_[3 * std::size_t(t[0]) + k], b = X_[3 * std::size_t(t[1]) + k], c = X_[3 * std::size_t(t[2]) + k];
    lo[k] = std::min({a, b, c});
    hi[k] = std::max({a, b, c});
  }
}

IntersectionGuard::Range IntersectionGuard::cells_of(uint32_t f) const {
  double lo[3], hi[3];
  box_of(&T_[3 * std::size_t(f)], lo, hi);
  Range r;
  for (int k = 0; k < 3; ++k) {
    r.lo[k] = cell_at(lo[k], k);
    r.hi[k] = cell_at(hi[k], k);
  }
  return r;
}

// A face spanning more cells than this (much larger than the grid's faces) is kept in big_,
// which every query looks at, instead of in hundreds of cells.
constexpr uint64_t kMaxCellsPerFace = 64;
// A query box spanning more cells than this walks the watched faces instead of the cells.
constexpr uint64_t kMaxCellsPerQuery = 4096;

uint64_t IntersectionGuard::cell_count(const Range& r) {
  uint64_t n = 1;
  for (int k = 0; k < 3; ++k) n *= std::min<uint64_t>(uint64_t(int64_t(r.hi[k]) - r.lo[k] + 1), 1u << 20);
  return n;
}

void IntersectionGuard::insert(uint32_t f) {
  const Range r = cells_of(f);
  if (cell_count(r) > kMaxCellsPerFace) {
    big_.push_back(f);
    return;
  }
  for (int32_t x = r.lo[0]; x <= r.hi[0]; ++x)
    for (int32_t y = r.lo[1]; y <= r.hi[1]; ++y)
      for (int32_t z = r.lo[2]; z <= r.hi[2]; ++z) grid_[key(x, y, z)].push_back(f);
}

void IntersectionGuard::erase(uint32_t f) {
  const Range r = cells_of(f);
  auto take = [f](std::vector<uint32_t>& list) {
    const auto at = std::find(list.begin(), list.end(), f);
    if (at != list.end()) {
      *at = list.back();
      list.pop_back();
    }
  };
  if (cell_count(r) > kMaxCellsPerFace) {
    take(big_);
    return;
  }
  for (int32_t x = r.lo[0]; x <= r.hi[0]; ++x)
    for (int32_t y = r.lo[1]; y <= r.hi[1]; ++y)
      for (int32_t z = r.lo[2]; z <= r.hi[2]; ++z) {
        const auto it = grid_.find(key(x, y, z));
        if (it != grid_.end()) take(it->second);
      }
}

// Cell size: the mean edge length of the live watched faces, so a face spans about one to eight
// cells and a cell holds a few faces.
void IntersectionGuard::rebuild() {
  std::erase_if(list_, [&](uint32_t f) { return !face_alive_[f]; });
  live_ = live_at_build_ = list_.size();
  grid_.clear();
  big_.clear();
  if (list_.empty()) return;
  double sum = 0;
  double lo[3] = {origin_[0], origin_[1], origin_[2]}, hi[3] = {origin_[0], origin_[1], origin_[2]};
  for (const uint32_t f : list_) {
    const uint32_t* t = &T_[3 * std::size_t(f)];
    for (int i = 0; i < 3; ++i) {
      const double* a = X_ + 3 * std::size_t(t[i]);
      const double* b = X_ + 3 * std::size_t(t[(i + 1) % 3]);
      sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      for (int k = 0; k < 3; ++k) hi[k] = std::max(hi[k], a[k]);
    }
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  cell_ = std::max(sum / (3.0 * list_.size()), extent / (kCellLimit / 2));
  if (!(cell_ > 0)) cell_ = 1;
  inv_cell_ = 1 / cell_;
  grid_.reserve(2 * list_.size());
  for (const uint32_t f : list_) insert(f);
}

void IntersectionGuard::maybe_rebuild() {
  if (active() && 5 * live_ < 3 * live_at_build_) rebuild();
}

// A floating-point pre-test for the exact one: true when the corners of b that are not corners
// of a all lie clearly on one side of a's plane. Then b meets a's plane only in their shared
// corners, so the two faces meet properly or not at all. "Clearly": by a margin a million times
// the rounding error of the sign, so only near-touching pairs go to the exact test.
IntersectionGuard::Plane IntersectionGuard::plane_of(const uint32_t* a) const {
  Plane pl;
  const double* p = X_ + 3 * std::size_t(a[0]);
  const double* q = X_ + 3 * std::size_t(a[1]);
  const double* r = X_ + 3 * std::size_t(a[2]);
  const double e[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, f[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
  pl.n[0] = e[1] * f[2] - e[2] * f[1];
  pl.n[1] = e[2] * f[0] - e[0] * f[2];
  pl.n[2] = e[0] * f[1] - e[1] * f[0];
  pl.nn = std::abs(pl.n[0]) + std::abs(pl.n[1]) + std::abs(pl.n[2]);
  for (int k = 0; k < 3; ++k) pl.p[k] = p[k];
  return pl;
}

bool IntersectionGuard::apart(const Plane& pl, const uint32_t* a, const uint32_t* b) const {
  int side = 0;
  for (int k = 0; k < 3; ++k) {
    const uint32_t c = b[k];
    if (c == a[0] || c == a[1] || c == a[2]) continue;
    const double* x = X_ + 3 * std::size_t(c);
    const double d[3] = {x[0] - pl.p[0], x[1] - pl.p[1], x[2] - pl.p[2]};
    const double s = pl.n[0] * d[0] + pl.n[1] * d[1] + pl.n[2] * d[2];
    const double margin = 1e-9 * pl.nn * (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]));
    const int here = s > margin ? 1 : (s < -margin ? -1 : 0);
    if (here == 0 || (side != 0 && here != side)) return false;
    side = here;
  }
  return side != 0;
}

bool IntersectionGuard::crosses(const uint32_t* faces, uint32_t n, uint32_t u, uint32_t v, const uint32_t* skip,
                                uint32_t nskip) {
  // The moved faces with their new corners, their boxes and the box around them all.
  moved_.resize(n);
  double all_lo[3] = {INFINITY, INFINITY, INFINITY}, all_hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (uint32_t i = 0; i < n; ++i) {
    Moved& m = moved_[i];
    for (int k = 0; k < 3; ++k) {
      const uint32_t c = T_[3 * std::size_t(faces[i]) + k];
      m.t[k] = c == u ? v : c;
    }
    box_of(m.t, m.lo, m.hi);
    m.plane = plane_of(m.t);
    for (int k = 0; k < 3; ++k) {
      all_lo[k] = std::min(all_lo[k], m.lo[k]);
      all_hi[k] = std::max(all_hi[k], m.hi[k]);
    }
  }
  if (++stamp_ == 0) {
    std::fill(seen_.begin(), seen_.end(), 0u);
    stamp_ = 1;
  }
  // Each watched face near the moved ones is looked at once (stamped) against every moved face.
  auto meets = [&](uint32_t g) {
    if (seen_[g] == stamp_) return false;
    seen_[g] = stamp_;
    if (!face_alive_[g] || std::find(skip, skip + nskip, g) != skip + nskip) return false;
    const uint32_t* s = &T_[3 * std::size_t(g)];
    double lo[3], hi[3];
    box_of(s, lo, hi);
    if (lo[0] > all_hi[0] || lo[1] > all_hi[1] || lo[2] > all_hi[2] || hi[0] < all_lo[0] || hi[1] < all_lo[1] ||
        hi[2] < all_lo[2])
      return false;
    bool have_plane = false;
    Plane ps;
    for (const Moved& m : moved_) {
      if (lo[0] > m.hi[0] || lo[1] > m.hi[1] || lo[2] > m.hi[2] || hi[0] < m.lo[0] || hi[1] < m.lo[1] || hi[2] < m.lo[2])
        continue;
      if (apart(m.plane, m.t, s)) continue;
      if (!have_plane) {
        ps = plane_of(s);
        have_plane = true;
      }
      if (apart(ps, s, m.t)) continue;
      if (faces_intersect_improperly(X_, m.t, s)) return true;
    }
    return false;
  };
  for (const uint32_t g : big_)
    if (meets(g)) return true;
  Range q;
  for (int k = 0; k < 3; ++k) {
    q.lo[k] = cell_at(all_lo[k], k);
    q.hi[k] = cell_at(all_hi[k], k);
  }
  if (cell_count(q) > kMaxCellsPerQuery) {  // moved faces far larger than the grid's
    for (const uint32_t g : list_)
      if (watched_[g] && meets(g)) return true;
    return false;
  }
  for (int32_t x = q.lo[0]; x <= q.hi[0]; ++x)
    for (int32_t y = q.lo[1]; y <= q.hi[1]; ++y)
      for (int32_t z = q.lo[2]; z <= q.hi[2]; ++z) {
        const auto it = grid_.find(key(x, y, z));
        if (it == grid_.end()) continue;
        for (const uint32_t g : it->second)
          if (meets(g)) return true;
      }
  return false;
}

void IntersectionGuard::lift(const uint32_t* faces, uint32_t n) {
  for (uint32_t i = 0; i < n; ++i)
    if (watched_[faces[i]]) {
      erase(faces[i]);
      --live_;
    }
}

void IntersectionGuard::drop(const uint32_t* moved, uint32_t n) {
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t f = moved[i];
    if (!watched_[f]) {
      watched_[f] = 1;
      ++watched_count_;
      list_.push_back(f);
    }
    insert(f);
    ++live_;
  }
}

}  // namespace gravifix
