#pragma once
// Smooth value noise and the smoothstep ramp the synthetic sherds are shaped and coloured with.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "random.hpp"

namespace gravifix::sample {

/// 0 below e0, 1 above e1, the cubic Hermite ramp in between.
inline double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// Noise in [-1, 1] with features about `cell_mm` apart: hashed values at the lattice points,
/// blended bilinearly with smoothstep weights. `Hash` draws a lattice value; with `SignedCorners`
/// each corner is mapped to [-1, 1] before the blend, else the blend is (the two round apart in
/// the last bit, and each generator's outputs were made with its own).
template <uint64_t (*Hash)(uint64_t, uint64_t, uint64_t), bool SignedCorners>
class LatticeNoise {
 public:
  LatticeNoise() = default;
  LatticeNoise(uint64_t key, double cell_mm) : key_(key), inv_cell_(1.0 / cell_mm) {}
  double operator()(double x, double y) const {
    x *= inv_cell_;
    y *= inv_cell_;
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<uint64_t>(static_cast<int64_t>(fx));
    const auto iy = static_cast<uint64_t>(static_cast<int64_t>(fy));
    const double tx = ease(x - fx), ty = ease(y - fy);
    const double a = corner(ix, iy), b = corner(ix + 1, iy);
    const double c = corner(ix, iy + 1), d = corner(ix + 1, iy + 1);
    const double lo = a + (b - a) * tx, hi = c + (d - c) * tx;
    const double v = lo + (hi - lo) * ty;
    return SignedCorners ? v : 2.0 * v - 1.0;
  }

 private:
  static double ease(double t) { return t * t * (3.0 - 2.0 * t); }
  double corner(uint64_t i, uint64_t j) const {
    const double u = to_unit(Hash(key_, i, j));
    return SignedCorners ? 2.0 * u - 1.0 : u;
  }
  uint64_t key_ = 0;
  double inv_cell_ = 1.0;
};

/// The in-core scan sample's noise.
using ValueNoise = LatticeNoise<lattice_hash, false>;
/// The streamed sherd's noise (bench/gen_scan).
using StreamedNoise = LatticeNoise<lattice_hash_premixed, true>;

}  // namespace gravifix::sample
