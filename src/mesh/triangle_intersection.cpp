// Exact triangle-triangle intersection from orient2d/orient3d signs only.
//
// References: P. Guigue, O. Devillers, "Fast and Robust Triangle-Triangle Overlap Test Using
// Orientation Predicates", Journal of Graphics Tools 8(1), 2003 (the idea of deciding everything
// with orientation signs, starting with the two plane-side rejections); J. R. Shewchuk 1997 for
// the exact predicates themselves. Instead of G&D's case analysis of permuted vertices we reduce
// the non-coplanar case to segment/triangle tests, which keeps every degenerate configuration
// (vertex on a plane, edge in a plane, touching at a point) covered by one short argument:
//
//   For non-coplanar closed triangles T1, T2 whose planes meet in the line L, T1 n T2 is the
//   overlap of the segments T1 n L and T2 n L. Each end point of that overlap is an end point
//   of one of the two segments, and the end points of Ti n L lie on edges of Ti. So T1 and T2
//   meet iff some edge of one triangle meets the other triangle.
//
// Coplanar configurations are decided in a coordinate plane onto which the common plane
// projects bijectively: one where the exact orient2d of the projected triangle is non-zero.
// Dropping a coordinate is exact, so no rounding enters anywhere; there is no epsilon.
#include "triangle_intersection.hpp"

#include <cmath>
#include <cstddef>

#include "exact_predicates.hpp"

namespace gravifix {
namespace {

using exact::orient2d;
using exact::orient3d;

struct Point2 {
  double v[2];
};

// Drop coordinate `axis` and keep the other two in cyclic order.
inline Point2 project(const double* p, int axis) {
  return Point2{{p[(axis + 1) % 3], p[(axis + 2) % 3]}};
}

inline int orient(const Point2& a, const Point2& b, const Point2& c) {
  return orient2d(a.v, b.v, c.v);
}

// A coordinate plane on which triangle (t0,t1,t2) projects to a non-degenerate triangle, so
// that the projection is a bijection of the triangle's plane. The axis with the largest
// approximate normal component is tried first only because it gives the best-conditioned
// orient2d calls (fewest exact fallbacks); the choice is confirmed by an exact sign. Returns -1
// for a degenerate (collinear) triangle.
int projection_axis(const double* t0, const double* t1, const double* t2) {
  const double ux = t1[0] - t0[0], uy = t1[1] - t0[1], uz = t1[2] - t0[2];
  const double vx = t2[0] - t0[0], vy = t2[1] - t0[1], vz = t2[2] - t0[2];
  const double n[3] = {std::fabs(uy * vz - uz * vy), std::fabs(uz * vx - ux * vz),
                       std::fabs(ux * vy - uy * vx)};
  int order[3] = {0, 1, 2};
  for (int i = 0; i < 2; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (n[order[j]] > n[order[i]]) {
        const int tmp = order[i];
        order[i] = order[j];
        order[j] = tmp;
      }
  for (int axis : order)
    if (orient(project(t0, axis), project(t1, axis), project(t2, axis)) != 0) return axis;
  return -1;
}

// Lexicographic order; along one line it is a linear order compatible with the line's
// parametrisation, so it can compare positions of collinear points exactly.
inline bool lex_less(const Point2& a, const Point2& b) {
  return a.v[0] < b.v[0] || (a.v[0] == b.v[0] && a.v[1] < b.v[1]);
}

// Closed segments ab and cd share a point. Also correct when a segment degenerates to a point.
bool segments_intersect_2d(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const int o1 = orient(a, b, c);
  const int o2 = orient(a, b, d);
  if (o1 * o2 > 0) return false;  // c and d strictly on the same side of line ab
  const int o3 = orient(c, d, a);
  const int o4 = orient(c, d, b);
  if (o3 * o4 > 0) return false;
  if (o1 == 0 && o2 == 0) {
    // All four points on one line (or ab is a point lying on line cd): compare intervals.
    const Point2& ab_lo = lex_less(b, a) ? b : a;
    const Point2& ab_hi = lex_less(b, a) ? a : b;
    const Point2& cd_lo = lex_less(d, c) ? d : c;
    const Point2& cd_hi = lex_less(d, c) ? c : d;
    return !lex_less(ab_hi, cd_lo) && !lex_less(cd_hi, ab_lo);
  }
  // Not collinear: neither segment has the other strictly on one side, so they cross or touch.
  return true;
}

// p lies in the closed non-degenerate triangle t: no two edge orientations strictly disagree.
bool point_in_triangle_2d(const Point2& p, const Point2 t[3]) {
  const int s0 = orient(t[0], t[1], p);
  const int s1 = orient(t[1], t[2], p);
  if (s0 * s1 < 0) return false;
  const int s2 = orient(t[2], t[0], p);
  return s0 * s2 >= 0 && s1 * s2 >= 0;
}

// Closed segment ab meets the closed non-degenerate triangle t.
bool segment_triangle_2d(const Point2& a, const Point2& b, const Point2 t[3]) {
  if (point_in_triangle_2d(a, t) || point_in_triangle_2d(b, t)) return true;
  return segments_intersect_2d(a, b, t[0], t[1]) || segments_intersect_2d(a, b, t[1], t[2]) ||
         segments_intersect_2d(a, b, t[2], t[0]);
}

// Closed non-degenerate triangles p and q share a point: either the boundaries cross, or one
// triangle contains the other, in which case it contains its vertices.
bool triangles_intersect_2d(const Point2 p[3], const Point2 q[3]) {
  for (int i = 0; i < 3; ++i)
    if (point_in_triangle_2d(p[i], q) || point_in_triangle_2d(q[i], p)) return true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (segments_intersect_2d(p[i], p[(i + 1) % 3], q[j], q[(j + 1) % 3])) return true;
  return false;
}

inline bool strictly_same_side(int s, int t) { return s * t > 0; }

// A non-degenerate triangle with the coplanar-projection axis computed on first use.
struct Triangle {
  const double* v[3];
  int axis = -2;  // -2: not computed yet

  int projection() {
    if (axis == -2) axis = projection_axis(v[0], v[1], v[2]);
    return axis;
  }
};

// Closed segment ab meets the closed triangle t, given sa, sb = orient3d(t, a), orient3d(t, b).
bool segment_triangle_3d(const double* a, const double* b, int sa, int sb, Triangle& t) {
  if (strictly_same_side(sa, sb)) return false;
  if (sa == 0 && sb == 0) {
    // The segment lies in the triangle's plane.
    const int axis = t.projection();
    if (axis < 0) return false;  // degenerate triangle: outside the precondition
    const Point2 tp[3] = {project(t.v[0], axis), project(t.v[1], axis), project(t.v[2], axis)};
    return segment_triangle_2d(project(a, axis), project(b, axis), tp);
  }
  // The line ab crosses the plane in a single point X, and X lies on the segment. The signed
  // volume orient3d(a, b, ti, tj) equals (b-a).((ti-X)x(tj-X)): the in-plane orientation of
  // (X, ti, tj) times the common sign of (b-a).normal. So X is in the closed triangle iff the
  // three signs do not strictly disagree.
  const int o0 = orient3d(a, b, t.v[0], t.v[1]);
  const int o1 = orient3d(a, b, t.v[1], t.v[2]);
  if (o0 * o1 < 0) return false;
  const int o2 = orient3d(a, b, t.v[2], t.v[0]);
  return o0 * o2 >= 0 && o1 * o2 >= 0;
}

inline bool all_strictly_same_side(const int s[3]) {
  return (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0);
}

bool triangles_intersect_impl(Triangle& p, Triangle& q) {
  int sq[3];  // side of q's vertices w.r.t. p's plane
  for (int i = 0; i < 3; ++i) sq[i] = orient3d(p.v[0], p.v[1], p.v[2], q.v[i]);
  if (all_strictly_same_side(sq)) return false;
  if (sq[0] == 0 && sq[1] == 0 && sq[2] == 0) {
    const int axis = p.projection();
    if (axis < 0) return false;
    const Point2 pp[3] = {project(p.v[0], axis), project(p.v[1], axis), project(p.v[2], axis)};
    const Point2 qp[3] = {project(q.v[0], axis), project(q.v[1], axis), project(q.v[2], axis)};
    return triangles_intersect_2d(pp, qp);
  }
  int sp[3];  // side of p's vertices w.r.t. q's plane; not all zero, or sq would be all zero
  for (int i = 0; i < 3; ++i) sp[i] = orient3d(q.v[0], q.v[1], q.v[2], p.v[i]);
  if (all_strictly_same_side(sp)) return false;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (segment_triangle_3d(p.v[i], p.v[j], sp[i], sp[j], q)) return true;
  }
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (segment_triangle_3d(q.v[i], q.v[j], sq[i], sq[j], p)) return true;
  }
  return false;
}

inline bool has_repeated_index(const uint32_t f[3]) {
  return f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
}

}  // namespace

bool triangles_intersect(const double* p0, const double* p1, const double* p2, const double* q0,
                         const double* q1, const double* q2) {
  Triangle p{{p0, p1, p2}};
  Triangle q{{q0, q1, q2}};
  return triangles_intersect_impl(p, q);
}

bool faces_intersect_improperly_nondegenerate(const double* positions, const uint32_t a[3],
                                              const uint32_t b[3]) {
  // Which corners are shared (by index).
  int shared = 0;
  int a_shared[3] = {-1, -1, -1};  // for each corner of a, the matching corner of b or -1
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        a_shared[i] = j;
        ++shared;
      }
  auto pa = [&](int i) { return positions + 3 * static_cast<std::size_t>(a[i]); };
  auto pb = [&](int j) { return positions + 3 * static_cast<std::size_t>(b[j]); };

  if (shared == 0) return triangles_intersect(pa(0), pa(1), pa(2), pb(0), pb(1), pb(2));
  if (shared == 3) return true;  // the same face twice (in any corner order)

  if (shared == 1) {
    // Rotate both faces so the shared vertex comes first: A = (v, a1, a2), B = (v, b1, b2).
    int ia = 0;
    while (a_shared[ia] < 0) ++ia;
    const int ib = a_shared[ia];
    Triangle ta{{pa(ia), pa((ia + 1) % 3), pa((ia + 2) % 3)}};
    Triangle tb{{pb(ib), pb((ib + 1) % 3), pb((ib + 2) % 3)}};
    // They meet beyond v iff an edge opposite v meets the other face: the ray from v through
    // another common point leaves each face through its opposite edge, and the nearer exit
    // point lies in both faces. Conversely the opposite edges do not contain v.
    // Cheap exits first (the common case on a surface): when a1 and a2 lie strictly on one side
    // of B's plane, A touches that plane only at v, so the faces cannot meet elsewhere.
    const int sa1 = orient3d(tb.v[0], tb.v[1], tb.v[2], ta.v[1]);
    const int sa2 = orient3d(tb.v[0], tb.v[1], tb.v[2], ta.v[2]);
    if (strictly_same_side(sa1, sa2)) return false;
    const int sb1 = orient3d(ta.v[0], ta.v[1], ta.v[2], tb.v[1]);
    const int sb2 = orient3d(ta.v[0], ta.v[1], ta.v[2], tb.v[2]);
    if (strictly_same_side(sb1, sb2)) return false;
    return segment_triangle_3d(ta.v[1], ta.v[2], sa1, sa2, tb) ||
           segment_triangle_3d(tb.v[1], tb.v[2], sb1, sb2, ta);
  }

  // shared == 2: edge (u, v) with opposite corners oa in a and ob in b. Non-coplanar faces meet
  // only along the common line of their planes, i.e. exactly on the edge uv. Coplanar faces
  // overlap iff the opposite corners lie on the same side of uv.
  int ia = 0;
  while (a_shared[ia] >= 0) ++ia;  // the unshared corner of a
  int ib = 0;
  while (ib == a_shared[0] || ib == a_shared[1] || ib == a_shared[2]) ++ib;
  const double* u = pa((ia + 1) % 3);
  const double* v = pa((ia + 2) % 3);
  const double* oa = pa(ia);
  const double* ob = pb(ib);
  if (orient3d(u, v, oa, ob) != 0) return false;
  const int axis = projection_axis(u, v, oa);
  if (axis < 0) return false;
  const Point2 u2 = project(u, axis), v2 = project(v, axis);
  // Non-zero by the choice of axis; ob's sign is non-zero too since b is non-degenerate and the
  // projection is a bijection of the common plane.
  return orient(u2, v2, project(oa, axis)) == orient(u2, v2, project(ob, axis));
}

bool faces_intersect_improperly(const double* positions, const uint32_t a[3], const uint32_t b[3]) {
  if (has_repeated_index(a) || has_repeated_index(b)) return false;
  const double* a0 = positions + 3 * static_cast<std::size_t>(a[0]);
  const double* a1 = positions + 3 * static_cast<std::size_t>(a[1]);
  const double* a2 = positions + 3 * static_cast<std::size_t>(a[2]);
  const double* b0 = positions + 3 * static_cast<std::size_t>(b[0]);
  const double* b1 = positions + 3 * static_cast<std::size_t>(b[1]);
  const double* b2 = positions + 3 * static_cast<std::size_t>(b[2]);
  if (exact::collinear3d(a0, a1, a2) || exact::collinear3d(b0, b1, b2)) return false;
  return faces_intersect_improperly_nondegenerate(positions, a, b);
}

}  // namespace gravifix
