#include "convert.hpp"
#include "gravifix/compare.hpp"
#include "mesh/surface_distance.hpp"

namespace gravifix::api {

namespace {

Distances to_public(const DistanceStats& s) {
  Distances d;
  d.max = s.max;
  d.mean = s.mean;
  d.rms = s.rms;
  d.samples = s.samples;
  return d;
}

}  // namespace

Comparison compare(Mesh a, Mesh b) {
  detail::check_mesh(a, "compare: mesh A");
  detail::check_mesh(b, "compare: mesh B");
  const IndexedMesh ia = detail::to_internal(std::move(a)), ib = detail::to_internal(std::move(b));
  // As `gravifix compare` refuses a file without surface (the distances would be infinite).
  if (surface_face_count(ia) == 0) throw InputError("compare: mesh A has no face with three finite corners");
  if (surface_face_count(ib) == 0) throw InputError("compare: mesh B has no face with three finite corners");
  const SurfaceComparison c = compare_surfaces(ia, ib);
  Comparison out;
  out.a_to_b = to_public(c.a_to_b);
  out.b_to_a = to_public(c.b_to_a);
  out.hausdorff = c.hausdorff;
  out.diagonal_a = c.diagonal_a;
  out.hausdorff_percent = c.diagonal_a > 0 ? 100 * c.hausdorff / c.diagonal_a : 0;
  return out;
}

}  // namespace gravifix::api
