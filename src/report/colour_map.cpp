#include "colour_map.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace gravifix::report {
namespace {

// Viridis at ten evenly spaced points (R's viridis(10)); the 256 entries between them are linear
// in sRGB, which keeps the map's even lightness to within a step of the full table.
constexpr std::array<std::array<int, 3>, 10> kStops = {{{0x44, 0x01, 0x54},
                                                        {0x48, 0x28, 0x78},
                                                        {0x3e, 0x4a, 0x89},
                                                        {0x31, 0x68, 0x8e},
                                                        {0x26, 0x82, 0x8e},
                                                        {0x1f, 0x9e, 0x89},
                                                        {0x35, 0xb7, 0x79},
                                                        {0x6d, 0xcd, 0x59},
                                                        {0xb4, 0xde, 0x2c},
                                                        {0xfd, 0xe7, 0x25}}};

std::array<Rgb, 256> make_table() {
  std::array<Rgb, 256> t{};
  for (int i = 0; i < 256; ++i) {
    const double s = double(i) / 255.0 * double(kStops.size() - 1);
    const int k = std::min(int(s), int(kStops.size()) - 2);
    const double f = s - double(k);
    auto mix = [&](int c) {
      return uint8_t(std::lround(double(kStops[std::size_t(k)][std::size_t(c)]) * (1 - f) +
                                 double(kStops[std::size_t(k) + 1][std::size_t(c)]) * f));
    };
    t[std::size_t(i)] = {mix(0), mix(1), mix(2)};
  }
  return t;
}

const std::array<Rgb, 256> kTable = make_table();

}  // namespace

Rgb viridis_entry(int i) { return kTable[std::size_t(std::clamp(i, 0, 255))]; }

Rgb viridis(double t) {
  if (!(t > 0)) return kTable[0];
  if (t >= 1) return kTable[255];
  return kTable[std::size_t(t * 255.0 + 0.5)];
}

std::string hex(Rgb c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c.r, c.g, c.b);
  return b;
}

}  // namespace gravifix::report
