#pragma once
// A broken edge's outline, shared by the in-core and the streamed sherd: an offset (mm) along one
// side of the sherd as a function of t in [0, 1] along it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "random.hpp"

namespace gravifix::sample {

/// A few straight fracture segments (piecewise linear over Knots knots, blended across the whole
/// face) and two small jag waves, which the caller fades in from the edge (jag_weight) so their
/// shear stays local and never adds up with the other sides'.
template <std::size_t Knots>
class Outline {
 public:
  Outline() = default;
  Outline(Rng& rng, double knot_amp, double jag_amp) {
    constexpr double kTwoPi = 2.0 * std::numbers::pi;
    for (double& k : knots_) k = rng.uniform(-knot_amp, knot_amp);
    amp_[0] = jag_amp * rng.uniform(0.7, 1.0);
    amp_[1] = 0.4 * jag_amp * rng.uniform(0.7, 1.0);
    len_[0] = rng.uniform(6.0, 8.0);
    len_[1] = rng.uniform(2.6, 3.4);
    phase_[0] = rng.uniform(0.0, kTwoPi);
    phase_[1] = rng.uniform(0.0, kTwoPi);
  }
  /// The inner face's outline: this one shifted by a smooth slant (the fracture is not
  /// perpendicular to the wall) with its own jags.
  Outline slanted(Rng& rng, double slant_amp) const {
    Outline o(rng, slant_amp, amp_[0] / 0.85);
    for (std::size_t k = 0; k < Knots; ++k) o.knots_[k] += knots_[k];
    return o;
  }
  double base(double t) const {
    const double x = std::clamp(t, 0.0, 1.0) * static_cast<double>(Knots - 1);
    const auto seg = std::min(static_cast<std::size_t>(x), Knots - 2);
    const double f = x - static_cast<double>(seg);
    return knots_[seg] + (knots_[seg + 1] - knots_[seg]) * f;
  }
  /// The jags at `mm` millimetres along the side.
  double jag(double mm) const {
    constexpr double kTwoPi = 2.0 * std::numbers::pi;
    return amp_[0] * std::sin(kTwoPi * mm / len_[0] + phase_[0]) +
           amp_[1] * std::sin(kTwoPi * mm / len_[1] + phase_[1]);
  }

 private:
  std::array<double, Knots> knots_{};
  std::array<double, 2> amp_{}, len_{1.0, 1.0}, phase_{};
};

constexpr double kJagFade = 6.0;  // mm: a break's jags fade out this far into the face

/// 1 on the edge, 0 from kJagFade inward, smooth in between.
inline double jag_weight(double distance_mm) {
  const double t = std::max(0.0, 1.0 - distance_mm / kJagFade);
  return t * t;
}

}  // namespace gravifix::sample
