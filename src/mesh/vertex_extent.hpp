#pragma once
// What counts as a scan's coordinates. A header that declares another vertex layout than the
// data (a property order, a type) decodes bytes of colours and neighbouring fields as
// coordinates: hundreds of vertices land anywhere up to 1e38 (float) or 1e300 (double) while the
// rest of the scan is 100 units wide. Every triangle at such a vertex then crosses every other,
// and the intersection search, hole filling and refinement do quadratic work on a 5K-face file
// (measured: 13 s and 450 MB for `clean` of a 4.6K-face sample read one byte off). A scanner's own
// outliers are a handful of vertices. So: the robust box of the vertices is the quartile box
// widened by kBoxSpans interquartile ranges per axis; a vertex outside it, or with a coordinate
// beyond kAbsurd, is far; more far vertices than a scanner makes (misread()) means the records
// were probably misread, and `clean`/`run` refuse the file rather than spend minutes on it.
#include <cstdint>
#include <functional>
#include <string>

#include "core/indexed_mesh.hpp"

namespace gravifix {

struct VertexExtent {
  /// Quartile box widened by this many interquartile ranges (of the widest axis when an axis is
  /// flat): a scanner's rim outliers, a few scan widths out, stay inside; garbage does not.
  static constexpr double kBoxSpans = 64;
  /// An exact orientation test multiplies three coordinate differences: a little past this
  /// magnitude the product overflows a double (max 1.8e308). No scanner measures that far.
  static constexpr double kAbsurd = 1e100;
  /// Far vertices a scan may have before its records are called misread: 16, or one in 1024.
  static constexpr uint64_t kFarAllowed = 16, kFarFraction = 1024;

  double q1[3] = {0, 0, 0}, q3[3] = {0, 0, 0};  // per axis, the quartiles of the finite vertices
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the robust box
  uint64_t finite = 0;  // finite vertices measured (NaN/Inf ones are counted elsewhere)
  uint64_t far = 0;     // finite vertices outside the box or beyond kAbsurd

  bool misread() const { return far > kFarAllowed && far > finite / kFarFraction; }
};

/// Measures `vertices` positions given by position(v, p): quartiles from an even sample of at most
/// 2^18 vertices, then one pass counting the far ones. O(V) time, O(1) memory beyond the sample.
VertexExtent measure_vertex_extent(uint64_t vertices, const std::function<void(uint64_t v, double p[3])>& position);
VertexExtent measure_vertex_extent(const IndexedMesh& mesh);

/// "<path>: N of V vertices lie far outside the extent of the rest ...": the refusal of `clean` and
/// `run`, and the note of `diagnose`.
std::string misread_message(const std::string& path, const VertexExtent& e);

}  // namespace gravifix
