// The clean log as text for people and as JSON for machines (the format is in clean_report.hpp).
#include "clean_report.hpp"

#include <cstdio>
#include <sstream>

#include "status_string.hpp"
#include "stream/json_text.hpp"

namespace gravifix {

namespace {

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f s", s);
  return b;
}

void diagnosis_text(std::ostringstream& o, const char* title, const MeshDiagnosis& d, uint64_t si) {
  o << title << ": " << d.vertices << " vertices, " << d.faces << " faces, " << d.shells << " shells, "
    << d.boundary_loops << " boundary loops (" << d.boundary_edges << " edges), " << d.nonmanifold_edges
    << " non-manifold edges, " << d.nonmanifold_vertices << " non-manifold vertices, " << d.degenerate_faces
    << " degenerate faces, " << d.duplicate_vertices << " duplicate vertices, " << d.duplicate_faces
    << " duplicate faces, " << d.inconsistent_edges << " inconsistent edges, " << si << " intersecting pairs\n";
}

void diagnosis_json(std::ostringstream& o, const MeshDiagnosis& d, uint64_t si) {
  o << "{\"vertices\": " << d.vertices << ", \"faces\": " << d.faces << ", \"shells\": " << d.shells
    << ", \"boundary_loops\": " << d.boundary_loops << ", \"boundary_edges\": " << d.boundary_edges
    << ", \"nonmanifold_edges\": " << d.nonmanifold_edges << ", \"nonmanifold_vertices\": " << d.nonmanifold_vertices
    << ", \"degenerate_faces\": " << d.degenerate_faces << ", \"duplicate_vertices\": " << d.duplicate_vertices
    << ", \"duplicate_faces\": " << d.duplicate_faces << ", \"unreferenced_vertices\": " << d.unreferenced_vertices
    << ", \"invalid_vertices\": " << d.invalid_vertices << ", \"inconsistent_edges\": " << d.inconsistent_edges
    << ", \"intersecting_pairs\": " << si << ", \"area\": " << json_number(d.area) << "}";
}

}  // namespace

std::string clean_log_text(const std::string& input_path, const CleanLog& l) {
  std::ostringstream o;
  o << "gravifix clean " << input_path << "\n";
  diagnosis_text(o, "input", l.input, l.input_intersecting_pairs);
  o << "1 load and weld: " << l.invalid_vertices_dropped << " invalid (NaN/Inf) vertices and "
    << l.invalid_faces_dropped << " faces using them or out-of-range indices dropped; " << l.vertices_welded
    << " vertices welded into identical ones; " << l.repeated_index_faces_dropped
    << " repeated-index faces and " << l.duplicate_faces_dropped << " duplicate faces dropped\n";
  o << "2 topology: " << l.nonmanifold_edge_faces_dropped << " faces dropped at non-manifold edges (the "
    << l.rim_edges_made_native << " edges this opened on a native hole's rim are native: the hole widens); "
    << l.nonmanifold_vertices_split << " vertex copies made splitting non-manifold vertices; " << l.faces_flipped
    << " faces flipped for consistent orientation; " << l.nonorientable_faces_dropped
    << " faces dropped to cut non-orientable seams\n";
  o << "3 components: " << l.components_in << " in; join tolerance " << l.join_tolerance << " (= "
    << (l.median_edge_length > 0 ? l.join_tolerance / l.median_edge_length : 0) << " x median edge length "
    << l.median_edge_length << "); " << l.components_joined << " joined (" << l.vertices_snapped
    << " vertices snapped); " << l.removed_components.size() << " removed\n";
  for (const auto& c : l.removed_components)
    o << "    removed component: " << c.faces << " faces, area " << c.area << "\n";
  o << "  pinches: " << l.pinch_vertices << " points where the surface touched itself; " << l.pinch_faces_removed
    << " faces of the smaller fans removed there (the native hole widens by them)\n";
  o << "4 native boundaries: " << l.native_boundary_edges << " edges in " << l.native_boundary_loops << " loops\n";
  for (const auto& it : l.iterations)
    o << "5 iteration " << it.index << ": found " << it.degenerate_faces << " degenerate faces, "
      << it.topology_defects << " topology defects, " << it.intersecting_pairs << " intersecting pairs; removed "
      << it.faces_removed << " faces; filled " << it.holes_filled << " created holes with " << it.faces_added
      << " faces and " << it.vertices_added << " new vertices"
      << (it.faces_undone ? "; not converging: the last fill's " + std::to_string(it.faces_undone) +
                                " faces removed again, loop stopped"
                          : std::string())
      << " (" << seconds(it.seconds) << ")\n";
  diagnosis_text(o, "output", l.output, l.output_intersecting_pairs);
  o << "native boundary edges kept: " << (l.native_boundary_edges - l.native_edges_missing) << " of "
    << l.native_boundary_edges << "; unreferenced vertices dropped: " << l.unreferenced_vertices_dropped << "\n";
  o << "timings:";
  for (const auto& t : l.timings) o << " " << t.step << " " << seconds(t.seconds) << ";";
  o << "\n";
  if (l.success) {
    o << "result: clean (every check passed)\n";
  } else {
    o << "result: PARTIAL, remaining:";
    for (const auto& r : l.remaining) o << " " << r;
    o << "\n";
  }
  o << "status: " << clean_status(l).str() << "\n";
  return o.str();
}

std::string clean_log_json(const std::string& input_path, const CleanLog& l) {
  std::ostringstream o;
  o << "{\"input_file\": " << json_string(input_path) << ",\n \"input\": ";
  diagnosis_json(o, l.input, l.input_intersecting_pairs);
  o << ",\n \"weld\": {\"invalid_vertices_dropped\": " << l.invalid_vertices_dropped
    << ", \"invalid_faces_dropped\": " << l.invalid_faces_dropped << ", \"vertices_welded\": " << l.vertices_welded
    << ", \"repeated_index_faces_dropped\": " << l.repeated_index_faces_dropped
    << ", \"duplicate_faces_dropped\": " << l.duplicate_faces_dropped << "},\n \"topology\": {"
    << "\"nonmanifold_edge_faces_dropped\": " << l.nonmanifold_edge_faces_dropped
    << ", \"rim_edges_made_native\": " << l.rim_edges_made_native
    << ", \"nonmanifold_vertex_copies\": " << l.nonmanifold_vertices_split << ", \"faces_flipped\": " << l.faces_flipped
    << ", \"nonorientable_faces_dropped\": " << l.nonorientable_faces_dropped << "},\n \"components\": {\"in\": "
    << l.components_in << ", \"median_edge_length\": " << json_number(l.median_edge_length)
    << ", \"join_tolerance\": " << json_number(l.join_tolerance) << ", \"joined\": " << l.components_joined
    << ", \"vertices_snapped\": " << l.vertices_snapped << ", \"pinch_vertices\": " << l.pinch_vertices
    << ", \"pinch_faces_removed\": " << l.pinch_faces_removed << ", \"removed\": [";
  for (std::size_t i = 0; i < l.removed_components.size(); ++i)
    o << (i ? ", " : "") << "{\"faces\": " << l.removed_components[i].faces
      << ", \"area\": " << json_number(l.removed_components[i].area) << "}";
  o << "]},\n \"native\": {\"edges\": " << l.native_boundary_edges << ", \"loops\": " << l.native_boundary_loops
    << ", \"missing\": " << l.native_edges_missing << "},\n \"iterations\": [";
  for (std::size_t i = 0; i < l.iterations.size(); ++i) {
    const auto& it = l.iterations[i];
    o << (i ? ",\n   " : "\n   ") << "{\"index\": " << it.index << ", \"degenerate_faces\": " << it.degenerate_faces
      << ", \"topology_defects\": " << it.topology_defects << ", \"intersecting_pairs\": " << it.intersecting_pairs
      << ", \"faces_removed\": " << it.faces_removed << ", \"holes_filled\": " << it.holes_filled
      << ", \"faces_added\": " << it.faces_added << ", \"vertices_added\": " << it.vertices_added
      << ", \"seconds\": " << json_number(it.seconds) << "}";
  }
  o << "],\n \"output\": ";
  diagnosis_json(o, l.output, l.output_intersecting_pairs);
  o << ",\n \"timings\": [";
  for (std::size_t i = 0; i < l.timings.size(); ++i)
    o << (i ? ", " : "") << "{\"step\": " << json_string(l.timings[i].step)
      << ", \"seconds\": " << json_number(l.timings[i].seconds) << "}";
  o << "],\n \"success\": " << (l.success ? "true" : "false") << ", \"remaining\": [";
  for (std::size_t i = 0; i < l.remaining.size(); ++i) o << (i ? ", " : "") << json_string(l.remaining[i]);
  o << "],\n \"status\": " << json_string(clean_status(l).str()) << "}\n";
  return o.str();
}

}  // namespace gravifix
