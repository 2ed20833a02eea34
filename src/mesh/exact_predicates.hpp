#pragma once
// Exact geometric predicates on double coordinates: a fast floating-point evaluation with a
// forward error bound, and an exact expansion-arithmetic fallback when the bound cannot decide
// the sign (Shewchuk 1997, "Adaptive precision floating-point arithmetic and fast robust
// geometric predicates"). The sign returned is the sign of the exact real-number determinant
// for the given double inputs: no epsilon.
namespace gravifix::exact {

/// Sign (+1, 0, -1) of orient2d: positive when a, b, c are counter-clockwise.
int orient2d(const double a[2], const double b[2], const double c[2]);

/// Sign (+1, 0, -1) of the orientation of d relative to the plane through a, b, c:
/// positive when d lies below the plane (a, b, c counter-clockwise seen from above), as Shewchuk.
int orient3d(const double a[3], const double b[3], const double c[3], const double d[3]);

/// True when a, b, c are collinear (or coincide), decided exactly: the triangle has zero area.
bool collinear3d(const double a[3], const double b[3], const double c[3]);

}  // namespace gravifix::exact
