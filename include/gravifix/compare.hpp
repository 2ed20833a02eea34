#pragma once
/// \file gravifix/compare.hpp
/// Distances between two surfaces (`gravifix compare`): from every surface vertex and face
/// centroid of one to the closest point of the other, both ways, exact closest points in double.
#include <cstdint>

#include "mesh.hpp"

namespace gravifix::api {

struct Distances {
  double max = 0, mean = 0, rms = 0;  // in scan units
  uint64_t samples = 0;
};

struct Comparison {
  Distances a_to_b, b_to_a;
  double hausdorff = 0;               // max of both maxima, in scan units
  double diagonal_a = 0;              // bounding-box diagonal of A's surface (for percentages)
  double hausdorff_percent = 0;       // hausdorff as % of diagonal_a
};

/// Compares A (the reference) and B. A surface is the faces with three finite corners.
/// \throw InputError when either has no such face, std::invalid_argument (index out of range,
///        arrays of inconsistent sizes).
Comparison compare(Mesh a, Mesh b);

}  // namespace gravifix::api
