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
// Dropping a coordinate is exact, so no rounding enters anywhere; there is no epsilon. In 2D,
// triangle/triangle and segment/triangle use the separating axis theorem in exact form (an edge
// line with the other shape strictly outside), and coplanar faces sharing a vertex reduce to an
// overlap test of their angular sectors at that vertex.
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

// The 2D tests below rest on the separating axis theorem for convex polygons, in exact form:
// two closed convex polygons are disjoint iff the supporting line of an edge of one of them has
// the other polygon strictly on its outer side. (The Minkowski difference P - Q is a convex
// polygon with edges parallel to edges of P or Q; the origin lies outside it iff it lies strictly
// outside one of those edges, which unfolds to the statement above.) A segment counts as a
// polygon whose two edges lie on its own line. Touching is therefore never mistaken for
// separation: a point on a line has orientation 0, never the strict outer sign.

// All of q[0..n) strictly on the side of the directed line ab where orient2d is `side`.
inline bool all_on_side(const Point2& a, const Point2& b, const Point2* q, int n, int side) {
  for (int k = 0; k < n; ++k)
    if (orient(a, b, q[k]) != side) return false;
  return true;
}

// Some edge line of the non-degenerate triangle t (orientation o) has q[0..n) strictly outside.
inline bool separated_by_edge_of(const Point2 t[3], int o, const Point2* q, int n) {
  for (int i = 0; i < 3; ++i)
    if (all_on_side(t[i], t[(i + 1) % 3], q, n, -o)) return true;
  return false;
}

// Closed segment ab meets the closed non-degenerate triangle t (also correct when a == b).
bool segment_triangle_2d(const Point2& a, const Point2& b, const Point2 t[3]) {
  const Point2 ab[2] = {a, b};
  if (separated_by_edge_of(t, orient(t[0], t[1], t[2]), ab, 2)) return false;
  return !all_on_side(a, b, t, 3, 1) && !all_on_side(a, b, t, 3, -1);
}

// Closed non-degenerate triangles p and q share a point.
bool triangles_intersect_2d(const Point2 p[3], const Point2 q[3]) {
  return !separated_by_edge_of(p, orient(p[0], p[1], p[2]), q, 3) &&
         !separated_by_edge_of(q, orient(q[0], q[1], q[2]), p, 3);
}

// The ray from v through x lies in the closed cone at v spanned by rays v->y1, v->y2, where
// o = orient2d(v, y1, y2) != 0 (so the cone is convex, its angle below pi): x is on y2's side of
// line v y1 (or on it) and on y1's side of line v y2 (or on it). x != v.
inline bool ray_in_cone(const Point2& v, const Point2& x, const Point2& y1, const Point2& y2,
                        int o) {
  return orient(v, y1, x) * o >= 0 && orient(v, x, y2) * o >= 0;
}

// Coplanar non-degenerate triangles (v, a1, a2) and (v, b1, b2) meet at a point other than v iff
// their angular sectors at v share more than v: each triangle coincides with its sector near v,
// and lies inside it. Two convex cones with a common apex share a ray iff a boundary ray of one
// lies in the other (the boundary rays of the intersection are boundary rays of the cones).
bool sectors_overlap(const Point2& v, const Point2& a1, const Point2& a2, const Point2& b1,
                     const Point2& b2) {
  const int oa = orient(v, a1, a2);
  const int ob = orient(v, b1, b2);
  return ray_in_cone(v, a1, b1, b2, ob) || ray_in_cone(v, a2, b1, b2, ob) ||
         ray_in_cone(v, b1, a1, a2, oa) || ray_in_cone(v, b2, a1, a2, oa);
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
    if (sa1 == 0 && sa2 == 0) {
      // A lies in B's plane: the faces are coplanar.
      const int axis = ta.projection();
      if (axis < 0) return false;
      return sectors_overlap(project(ta.v[0], axis), project(ta.v[1], axis),
                             project(ta.v[2], axis), project(tb.v[1], axis),
                             project(tb.v[2], axis));
    }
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
