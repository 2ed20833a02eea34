#include "convert.hpp"
#include "gravifix/diagnose.hpp"
#include "mesh/diagnose.hpp"
#include "mesh/diagnose_file.hpp"
#include "mesh/self_intersections.hpp"

namespace gravifix::api {

namespace {

void copy_counts(const MeshDiagnosis& m, Diagnosis& d) {
  d.vertices = m.vertices;
  d.faces = m.faces;
  d.shells = m.shells;
  d.welded_shells = m.welded_shells;
  d.boundary_edges = m.boundary_edges;
  d.boundary_loops = m.boundary_loops;
  d.nonmanifold_edges = m.nonmanifold_edges;
  d.nonmanifold_vertices = m.nonmanifold_vertices;
  d.inconsistent_edges = m.inconsistent_edges;
  d.degenerate_faces = m.degenerate_faces;
  d.duplicate_vertices = m.duplicate_vertices;
  d.duplicate_faces = m.duplicate_faces;
  d.unreferenced_vertices = m.unreferenced_vertices;
  d.invalid_vertices = m.invalid_vertices;
  d.euler_characteristic = m.euler_characteristic;
  d.area = m.area;
  d.bbox_diagonal = m.bbox_diagonal;
}

Diagnosis from_file(const FileDiagnosis& f) {
  Diagnosis d;
  copy_counts(f.mesh, d);
  if (f.intersections_checked) d.intersecting_pairs = static_cast<int64_t>(f.intersecting_pairs);
  d.header_vertices = f.header_vertices;
  d.header_faces = f.header_faces;
  d.point_cloud = f.point_cloud;
  d.has_colors = f.has_colors;
  d.read.polygons_triangulated = f.read.polygons_triangulated;
  d.read.faces_too_short = f.read.faces_too_short;
  d.read.invalid_faces = f.read.invalid_faces;
  d.read.nonfinite_vertices = f.read.nonfinite_vertices;
  d.needs_cleaning = f.needs_cleaning();
  d.seconds = f.total_seconds();
  return d;
}

}  // namespace

Diagnosis diagnose(const std::string& path, const DiagnoseOptions& options, const ProgressCallback& progress) {
  const detail::Reporter report(progress);
  report("diagnose");
  return detail::translate_errors([&] {
    gravifix::DiagnoseOptions o;
    o.intersections = options.intersections;
    return from_file(diagnose_file(path, o));
  });
}

Diagnosis diagnose(Mesh mesh, const DiagnoseOptions& options, const ProgressCallback& progress) {
  detail::check_mesh(mesh, "diagnose: mesh");
  const detail::Reporter report(progress);
  report("diagnose");
  const IndexedMesh im = detail::to_internal(std::move(mesh));
  // The same decision as a file's, from the same counts (FileDiagnosis::needs_cleaning).
  FileDiagnosis f;
  f.point_cloud = im.face_count() == 0;
  f.has_colors = im.has_colors();
  f.header_vertices = im.vertex_count();
  f.header_faces = im.face_count();
  f.mesh = diagnose_mesh(im, &f.timings);
  if (options.intersections) {
    report("intersections");
    f.intersections_checked = true;
    f.intersecting_pairs = find_self_intersections(im).pairs.size();
  }
  Diagnosis d = from_file(f);
  d.seconds = report.elapsed();
  return d;
}

}  // namespace gravifix::api
