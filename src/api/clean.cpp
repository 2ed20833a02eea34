#include "convert.hpp"
#include "gravifix/clean.hpp"
#include "mesh/clean.hpp"
#include "mesh/clean_report.hpp"
#include "mesh/status_string.hpp"

namespace gravifix::api {

CleanResult clean(Mesh mesh, const CleanOptions& options, const ProgressCallback& progress) {
  detail::check_mesh(mesh, "clean: mesh");
  const detail::Reporter report(progress);
  report("clean");
  return detail::translate_errors([&] {
    const IndexedMesh in = detail::to_internal(std::move(mesh));
    // Refused as `gravifix clean` refuses a file: no faces, or no face with a surface.
    if (in.face_count() == 0) throw gravifix::InputError("clean: the mesh has no faces: there is no surface to clean");
    uint64_t at_nonfinite = 0;
    for (std::size_t f = 0; f < in.face_count(); ++f) at_nonfinite += !in.finite_face(f);
    if (at_nonfinite == in.face_count())
      throw no_usable_triangle_error("clean: the mesh", in.face_count(), 0, 0, at_nonfinite);
    gravifix::CleanOptions o;
    o.max_iterations = options.max_iterations;
    o.join_tolerance_edges = options.join_tolerance_edges;
    o.refine = options.refine;
    gravifix::CleanResult r = clean_mesh(in, o);
    CleanResult out;
    out.success = r.log.success;
    out.remaining = r.log.remaining;
    out.original_vertex = std::move(r.original_vertex);
    out.status = clean_status(r.log).str();
    out.log = clean_log_text("mesh", r.log);
    out.log_json = clean_log_json("mesh", r.log);
    out.mesh = detail::to_public(std::move(r.mesh));
    report("clean", 1, 1, out.log);
    return out;
  });
}

}  // namespace gravifix::api
