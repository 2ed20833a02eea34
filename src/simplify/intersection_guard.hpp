#pragma once
// Keeps a simplification from pushing one part of a surface through another (the two sides of a
// thin sherd, a knife-edge rim, the lips of a narrow crack): each collapse that moves a watched
// face has its moved faces tested exactly against the watched faces near them, and is rejected
// when they would meet other than at a shared vertex or edge. Which faces to watch is the
// caller's choice (simplify_guarded watches the regions where an unguarded run made crossings);
// faces a watched collapse moves stay watched. Watched faces sit in a uniform grid whose cell
// size follows their mean edge length, rebuilt as collapses make them fewer and larger; a face
// far larger than the cells is kept in a short list every query looks at.
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace gravifix {

class IntersectionGuard {
 public:
  /// X: the input positions (xyz per vertex), T: the working corners (3 per face, updated in
  /// place by the caller), face_alive and watch: per face. Faces with repeated corners must be dead.
  void build(const double* X, const uint32_t* T, const uint8_t* face_alive, uint32_t face_count, const uint8_t* watch);

  bool active() const { return watched_count_ > 0; }
  bool watched(uint32_t f) const { return active() && watched_[f]; }
  uint64_t watched_faces() const { return watched_count_; }

  /// True when a face of `faces` (n ids, the faces of u that survive the collapse u -> v), with u
  /// replaced by v, would meet a watched face other than at a shared vertex or edge. Faces of
  /// `skip` (the faces of u before the collapse) are not tested against: they are the ones that
  /// move or vanish.
  bool crosses(const uint32_t* faces, uint32_t n, uint32_t u, uint32_t v, const uint32_t* skip, uint32_t nskip);

  /// Before a watched collapse changes the corners of its faces: takes every face of `faces` out
  /// of the grid. After it: `moved` (the surviving ones, with their new corners) go back in, all
  /// watched from now on.
  void lift(const uint32_t* faces, uint32_t n);
  void drop(const uint32_t* moved, uint32_t n);

  /// Rebuilds the grid when the live watched faces have grown (fewer, larger) since the last build.
  void maybe_rebuild();

 private:
  struct Range {
    int32_t lo[3], hi[3];
  };
  Range cells_of(uint32_t f) const;
  static uint64_t cell_count(const Range& r);
  int32_t cell_at(double c, int k) const;
  void box_of(const uint32_t* t, double* lo, double* hi) const;
  struct Plane {
    double n[3], p[3], nn;  // normal (not unit), a point, |n|_1
  };
  Plane plane_of(const uint32_t* a) const;
  bool apart(const Plane& pl, const uint32_t* a, const uint32_t* b) const;
  void insert(uint32_t f);
  void erase(uint32_t f);
  void rebuild();
  static uint64_t key(int32_t x, int32_t y, int32_t z);

  const double* X_ = nullptr;
  const uint32_t* T_ = nullptr;
  const uint8_t* face_alive_ = nullptr;
  std::vector<uint8_t> watched_;   // per face
  std::vector<uint32_t> list_;     // the watched faces (dead ones pruned at rebuilds)
  uint64_t watched_count_ = 0;
  uint64_t live_at_build_ = 0, live_ = 0;
  double origin_[3] = {0, 0, 0}, cell_ = 1, inv_cell_ = 1;
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid_;
  std::vector<uint32_t> big_;    // watched faces too large for the grid's cells
  struct Moved {
    uint32_t t[3];
    double lo[3], hi[3];
    Plane plane;
  };
  std::vector<Moved> moved_;     // crosses(): the moved faces
  std::vector<uint32_t> seen_;   // crosses(): per face, the stamp of the last call that looked at it
  uint32_t stamp_ = 0;
};

}  // namespace gravifix
