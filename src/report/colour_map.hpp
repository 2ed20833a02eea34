#pragma once
// Viridis (van der Walt & Smith 2015), the perceptually uniform map the heat maps use: lightness
// rises evenly from 0 to 1, it reads in grey print and for the common colour blindnesses.
#include <string>

#include "image.hpp"

namespace gravifix::report {

/// t in [0, 1] (clamped; NaN gives 0) to its colour in a 256-entry table.
Rgb viridis(double t);

/// The table's colour at index i (0..255), for the colour bar.
Rgb viridis_entry(int i);

/// "#rrggbb".
std::string hex(Rgb c);

}  // namespace gravifix::report
