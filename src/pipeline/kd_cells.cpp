#include "kd_cells.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace gravifix {

KdCells::KdCells(std::vector<double> sample, uint32_t cells, const Box3& bounds) {
  build(sample, 0, sample.size() / 3, bounds, std::max<uint32_t>(1, cells));
  region_.resize(leaf_box_.size());
  regions_of(0, Region{{-INFINITY, -INFINITY, -INFINITY}, {INFINITY, INFINITY, INFINITY}});
}

void KdCells::regions_of(uint32_t n, Region r) {
  const Node& nd = nodes_[n];
  if (nd.axis < 0) {
    region_[nd.cell] = r;
    return;
  }
  Region below = r, above = r;
  below.hi[nd.axis] = std::min(r.hi[nd.axis], nd.split);  // p < split goes down
  above.lo[nd.axis] = std::max(r.lo[nd.axis], nd.split);  // p >= split goes up
  regions_of(nd.child[0], below);
  regions_of(nd.child[1], above);
}

// Splits into exactly `cells` leaves: the lower side gets cells / 2 of them and the matching
// quantile of the sample, so cells hold about the same number of vertices for any count (not
// only powers of two: 37 planned clusters stay 37, and fewer cells mean fewer walls).
uint32_t KdCells::build(std::vector<double>& pts, std::size_t begin, std::size_t end, const Box3& box, uint32_t cells) {
  const uint32_t id = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  if (cells <= 1 || end - begin < 2) {
    nodes_[id].cell = static_cast<uint32_t>(leaf_box_.size());
    leaf_box_.push_back(box);
    return id;
  }
  const uint32_t lower_cells = cells / 2;
  Box3 sb;
  for (std::size_t i = begin; i < end; ++i) sb.add(&pts[3 * i]);
  int axis = 0;
  for (int c = 1; c < 3; ++c)
    if (sb.hi[c] - sb.lo[c] > sb.hi[axis] - sb.lo[axis]) axis = c;
  const std::size_t n = end - begin, mid = static_cast<std::size_t>(uint64_t(n) * lower_cells / cells);
  std::vector<std::array<double, 3>> tmp(n);
  for (std::size_t i = 0; i < n; ++i) tmp[i] = {pts[3 * (begin + i)], pts[3 * (begin + i) + 1], pts[3 * (begin + i) + 2]};
  std::nth_element(tmp.begin(), tmp.begin() + mid, tmp.end(),
                   [axis](const auto& a, const auto& b) { return a[axis] < b[axis]; });
  const double split = tmp[mid][axis];
  // Points equal to the split go up (cell_of's rule); partition the range that way.
  auto m = std::partition(tmp.begin(), tmp.end(), [&](const auto& a) { return a[axis] < split; });
  const std::size_t lower = static_cast<std::size_t>(m - tmp.begin());
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) pts[3 * (begin + i) + c] = tmp[i][c];
  tmp.clear();
  tmp.shrink_to_fit();
  Box3 lo_box = box, hi_box = box;
  lo_box.hi[axis] = split;
  hi_box.lo[axis] = split;
  nodes_[id].axis = axis;
  nodes_[id].split = split;
  const uint32_t a = build(pts, begin, begin + lower, lo_box, lower_cells);
  const uint32_t b = build(pts, begin + lower, end, hi_box, cells - lower_cells);
  nodes_[id].child[0] = a;
  nodes_[id].child[1] = b;
  return id;
}

uint32_t KdCells::cell_of(const double p[3]) const {
  uint32_t n = 0;
  while (nodes_[n].axis >= 0) n = nodes_[n].child[p[nodes_[n].axis] >= nodes_[n].split ? 1 : 0];
  return nodes_[n].cell;
}

void KdCells::set_reach(const std::vector<Box3>& extent) {
  for (Node& nd : nodes_)
    if (nd.axis < 0) {
      nd.reach = leaf_box_[nd.cell];
      if (nd.cell < extent.size() && !extent[nd.cell].empty()) nd.reach.add(extent[nd.cell]);
    }
  reach_of(0);
  // Each cell's solo box: its own box, cut on one side for every other reach that overlaps it
  // (the cut that keeps the most volume), then checked against all of them.
  const uint32_t nc = cell_count();
  std::vector<const Box3*> reach(nc);
  for (const Node& nd : nodes_)
    if (nd.axis < 0) reach[nd.cell] = &nd.reach;
  solo_.assign(nc, Box3());
  for (uint32_t c = 0; c < nc; ++c) {
    Box3 s = leaf_box_[c];
    bool ok = !s.empty();
    for (uint32_t d = 0; d < nc && ok; ++d) {
      if (d == c || !reach[d]->overlaps(s)) continue;
      const Box3& r = *reach[d];
      double best = -1;
      Box3 cut;
      for (int a = 0; a < 3; ++a)
        for (int side = 0; side < 2; ++side) {
          Box3 t = s;
          if (side == 0) t.hi[a] = std::nextafter(r.lo[a], -INFINITY);  // keep what lies below r
          else t.lo[a] = std::nextafter(r.hi[a], INFINITY);              // keep what lies above r
          if (t.lo[a] > t.hi[a]) continue;
          const double v = (t.hi[0] - t.lo[0]) * (t.hi[1] - t.lo[1]) * (t.hi[2] - t.lo[2]);
          if (v > best) best = v, cut = t;
        }
      if (best < 0) ok = false;
      else s = cut;
    }
    for (uint32_t d = 0; d < nc && ok; ++d) ok = d == c || !reach[d]->overlaps(s);
    if (ok) solo_[c] = s;
  }
}

void KdCells::reach_of(uint32_t n) {
  if (nodes_[n].axis < 0) return;
  reach_of(nodes_[n].child[0]);
  reach_of(nodes_[n].child[1]);
  Box3 r = nodes_[nodes_[n].child[0]].reach;
  r.add(nodes_[nodes_[n].child[1]].reach);
  nodes_[n].reach = r;
}

void KdCells::cells_reaching(const Box3& b, std::vector<uint32_t>& out) const {
  out.clear();
  uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top) {
    const Node& nd = nodes_[stack[--top]];
    if (!nd.reach.overlaps(b)) continue;
    if (nd.axis < 0) out.push_back(nd.cell);
    else {
      stack[top++] = nd.child[0];
      stack[top++] = nd.child[1];
    }
  }
  std::sort(out.begin(), out.end());
}

}  // namespace gravifix
