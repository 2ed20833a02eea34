#pragma once
// Exact triangle-triangle intersection tests built only on exact orient2d/orient3d signs, so no
// intersection is hidden or invented by rounding (Guigue & Devillers 2003 for the non-coplanar
// case; an exact 2D test on the coordinate plane where the triangle is non-degenerate otherwise).
#include <cstdint>

namespace gravifix {

/// True when the closed triangles (p0,p1,p2) and (q0,q1,q2) share at least one point.
/// Both triangles must be non-degenerate (not collinear).
bool triangles_intersect(const double* p0, const double* p1, const double* p2, const double* q0,
                         const double* q1, const double* q2);

/// True when two faces given by vertex indices and positions (xyz per vertex) meet other than at
/// a shared vertex or a shared edge (sharing decided by index):
///  - no shared index: any common point;
///  - one shared vertex v: a common point other than v;
///  - one shared edge: the faces are coplanar and lie on the same side of the edge (overlap);
///  - same three indices: always (the faces coincide).
/// Degenerate faces (collinear corners or repeated indices) are never reported: diagnose counts
/// them separately.
bool faces_intersect_improperly(const double* positions, const uint32_t a[3], const uint32_t b[3]);

/// faces_intersect_improperly for faces already known to be non-degenerate (three distinct
/// indices, corners not collinear): skips those checks, for callers that filtered faces once.
bool faces_intersect_improperly_nondegenerate(const double* positions, const uint32_t a[3],
                                              const uint32_t b[3]);

}  // namespace gravifix
