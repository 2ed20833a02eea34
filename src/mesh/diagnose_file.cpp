// One file's diagnosis: read, diagnose_mesh, the optional intersection search, with step timings.
#include "diagnose_file.hpp"

#include <chrono>

#include "self_intersections.hpp"
#include "spatial_order.hpp"
#include "vertex_extent.hpp"

namespace gravifix {

namespace {

bool is_known_vertex_property(const std::string& n) {
  static const char* known[] = {"x",   "y",     "z",    "nx",          "ny",          "nz",         "red",
                                "green", "blue", "alpha", "diffuse_red", "diffuse_green", "diffuse_blue",
                                "diffuse_alpha", "quality", "r", "g", "b", "a", "scalar_quality"};
  for (const char* k : known)
    if (n == k) return true;
  return false;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool FileDiagnosis::needs_cleaning() const {
  if (point_cloud) return false;  // nothing to clean: no surface
  const MeshDiagnosis& m = mesh;
  return m.nonmanifold_edges || m.nonmanifold_vertices || m.degenerate_faces || m.duplicate_vertices ||
         m.duplicate_faces || m.unreferenced_vertices || m.invalid_vertices || read.invalid_faces ||
         read.faces_too_short || m.shells > 1 || m.inconsistent_edges || intersecting_pairs || intersections_capped ||
         vertex_records_misread;
}

double FileDiagnosis::total_seconds() const {
  double s = 0;
  for (const auto& t : timings) s += t.seconds;
  return s;
}

FileDiagnosis diagnose_file(const std::string& path, const DiagnoseOptions& options) {
  FileDiagnosis r;
  r.path = path;
  auto t0 = std::chrono::steady_clock::now();
  PlyData data = read_ply(path, options.read);
  r.timings.push_back({"read", seconds_since(t0)});

  const PlyHeader& h = data.header;
  r.format = h.format;
  if (const PlyElement* v = h.element("vertex")) {
    r.header_vertices = v->count;
    for (const auto& p : v->properties)
      if (!is_known_vertex_property(p.name)) r.other_vertex_properties.push_back(p.name);
  }
  const PlyElement* f = h.element("face");
  r.header_faces = f ? f->count : 0;
  for (const auto& e : h.elements)
    if (e.name != "vertex" && e.name != "face") r.other_elements.push_back(e.name);
  r.read = data.stats;
  r.has_colors = data.stats.has_colors;
  r.has_normals = data.stats.has_normals;
  r.double_precision = data.mesh.double_precision;
  r.point_cloud = !f || f->count == 0;

  // The diagnosis and the intersection search would each renumber a mesh whose numbering jumps
  // about; with both to run, it is renumbered once here (only counts are reported).
  if (options.intersections && !numbering_is_local(data.mesh)) {
    t0 = std::chrono::steady_clock::now();
    IndexedMesh canonical;
    canonical_order(data.mesh, canonical);
    data.mesh = std::move(canonical);
    r.timings.push_back({"renumber", seconds_since(t0)});
  }
  r.mesh = diagnose_mesh(data.mesh, &r.timings);
  t0 = std::chrono::steady_clock::now();
  const VertexExtent extent = measure_vertex_extent(data.mesh);
  r.far_vertices = extent.far;
  r.vertex_records_misread = extent.misread();
  if (r.vertex_records_misread) r.misread_note = misread_message(path, extent);
  r.timings.push_back({"vertex extent", seconds_since(t0)});
  // On misread records every triangle at a far vertex crosses every other: the exact count is
  // quadratic in the faces and says nothing about the scan, so it is not made.
  if (options.intersections && !r.point_cloud && !r.vertex_records_misread) {
    t0 = std::chrono::steady_clock::now();
    // Capped: when most faces cross most others the exact count is quadratic in the faces.
    r.intersection_cap = intersection_candidate_cap(data.mesh.face_count());
    SelfIntersectionResult si = find_self_intersections(data.mesh, r.intersection_cap);
    r.intersections_checked = true;
    r.intersections_capped = !si.complete;
    r.intersecting_pairs = si.pairs.size();
    r.intersection_candidates = si.candidate_pairs;
    r.timings.push_back({"self-intersections", seconds_since(t0)});
  }
  return r;
}

}  // namespace gravifix
