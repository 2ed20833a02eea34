#pragma once
// The project's small 3-vector of doubles for geometry written out by hand (hole filling, patch
// refinement, surface distance, the synthetic samples, tests). Every operation is the plain
// component formula in one fixed order, so results do not depend on which file computes them.
#include <cmath>
#include <cstddef>

namespace gravifix {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
constexpr Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
constexpr bool is_zero(Vec3 a) { return a.x == 0 && a.y == 0 && a.z == 0; }
inline bool is_finite(Vec3 a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }
/// a / |a|, or a itself when it is zero.
inline Vec3 normalized(Vec3 a) {
  const double n = norm(a);
  return n > 0 ? a * (1.0 / n) : a;
}
/// a + (b - a) t.
constexpr Vec3 lerp(Vec3 a, Vec3 b, double t) { return a + (b - a) * t; }
/// Vertex v of a flat xyz array.
inline Vec3 vec3_at(const double* xyz, std::size_t v) { return {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]}; }

}  // namespace gravifix
