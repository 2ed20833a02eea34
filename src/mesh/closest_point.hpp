#pragma once
// The closest point of a triangle to a point, shared by the surface distance (compare, the
// levels' errors) and the synthetic data's defect injector.
#include <algorithm>
#include <cmath>
#include <utility>

#include "vec3.hpp"

namespace gravifix {


// Closest point of triangle abc to p, by the Voronoi regions of the triangle's features
// (Ericson, Real-Time Collision Detection, 5.1.5).
inline Vec3 closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  if (!std::isfinite(denom)) {  // degenerate triangle: the closest of its three edges' points
    double best = INFINITY;
    Vec3 out = a;
    for (auto [s, t] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const Vec3 st = t - s;
      const double l = dot(st, st);
      const double u = l > 0 ? std::clamp(dot(p - s, st) / l, 0.0, 1.0) : 0.0;
      const Vec3 q = s + u * st;
      const double d = dot(p - q, p - q);
      if (d < best) best = d, out = q;
    }
    return out;
  }
  return a + (vb * denom) * ab + (vc * denom) * ac;
}

}  // namespace gravifix
