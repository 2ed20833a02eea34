#pragma once
// Spatial cells for the out-of-core pipeline: a kd tree of quantile splits over a sample of vertex
// positions, so cells hold about the same number of vertices whatever the shape of the scan.
// Each cell also has a "reach": the union of its own box and the boxes of the faces it owns, which
// decides where a face must appear as a read-only ghost.
#include <cstdint>
#include <vector>

namespace gravifix {

/// Most cells a partition makes (cell ids fit 16 bits in its per-vertex arrays).
constexpr uint32_t kMaxCells = 65536;

struct Box3 {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  void add(const double p[3]) {
    for (int c = 0; c < 3; ++c) lo[c] = p[c] < lo[c] ? p[c] : lo[c], hi[c] = p[c] > hi[c] ? p[c] : hi[c];
  }
  void add(const Box3& b) {
    for (int c = 0; c < 3; ++c) lo[c] = b.lo[c] < lo[c] ? b.lo[c] : lo[c], hi[c] = b.hi[c] > hi[c] ? b.hi[c] : hi[c];
  }
  bool empty() const { return lo[0] > hi[0]; }
  bool overlaps(const Box3& b) const {
    for (int c = 0; c < 3; ++c)
      if (hi[c] < b.lo[c] || b.hi[c] < lo[c]) return false;
    return true;
  }
};

class KdCells {
 public:
  /// Splits `sample` (xyz per point) along the longest axis at quantiles into `cells` cells.
  KdCells(std::vector<double> sample, uint32_t cells, const Box3& bounds);

  uint32_t cell_count() const { return static_cast<uint32_t>(leaf_box_.size()); }
  /// The cell holding p (points on a split plane go to the upper side: deterministic).
  uint32_t cell_of(const double p[3]) const;
  /// The same, tried first against the cell `hint` (the last answer, for points in spatial
  /// order: a scan's consecutive faces nearly always share a cell, and the descent's branches are
  /// a fifth of a partition's time otherwise).
  uint32_t cell_of(const double p[3], uint32_t hint) const {
    const Region& r = region_[hint];
    if (r.lo[0] <= p[0] && p[0] < r.hi[0] && r.lo[1] <= p[1] && p[1] < r.hi[1] && r.lo[2] <= p[2] && p[2] < r.hi[2])
      return hint;
    return cell_of(p);
  }
  const Box3& cell_box(uint32_t c) const { return leaf_box_[c]; }

  /// Sets each cell's reach (its box united with `extent[c]`) and the inner nodes' unions.
  void set_reach(const std::vector<Box3>& extent);
  /// Cells whose reach overlaps b, ascending, into `out` (cleared first).
  void cells_reaching(const Box3& b, std::vector<uint32_t>& out) const;
  /// The same for the box b of a face that cell `owner` owns (so inside its reach): most such
  /// faces lie where no other cell reaches (`solo_`), and the answer is {owner} without a walk.
  void cells_reaching_owned(const Box3& b, uint32_t owner, std::vector<uint32_t>& out) const {
    if (in_solo(b, owner)) {
      out.assign(1, owner);
      return;
    }
    cells_reaching(b, out);
  }
  /// Whether b lies in cell c's solo box (the shortcut of cells_reaching_owned applies).
  bool in_solo(const Box3& b, uint32_t c) const {
    const Box3& s = solo_[c];
    return s.lo[0] <= b.lo[0] && b.hi[0] <= s.hi[0] && s.lo[1] <= b.lo[1] && b.hi[1] <= s.hi[1] && s.lo[2] <= b.lo[2] &&
           b.hi[2] <= s.hi[2];
  }

 private:
  struct Node {
    int axis = -1;        // -1: leaf
    double split = 0;
    uint32_t child[2] = {0, 0};
    uint32_t cell = 0;    // leaf: its cell id
    Box3 reach;
  };
  std::vector<Node> nodes_;
  std::vector<Box3> leaf_box_;
  // Per cell, exactly the points the descent sends there: lo <= p < hi on each axis (infinite on
  // the sides no split bounds).
  struct Region {
    double lo[3], hi[3];
  };
  std::vector<Region> region_;
  // Per cell, a box inside it that no other cell's reach overlaps (empty when none was found).
  std::vector<Box3> solo_;
  void regions_of(uint32_t n, Region r);
  uint32_t build(std::vector<double>& pts, std::size_t begin, std::size_t end, const Box3& box, uint32_t cells);
  void reach_of(uint32_t n);
};

}  // namespace gravifix
