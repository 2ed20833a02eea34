#include "report_format.hpp"

#include "stream/json_text.hpp"

#include <cctype>
#include <cstdio>
#include <iomanip>
#include <sstream>

namespace gravifix::cli {

namespace {

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

std::string extras(const FileDiagnosis& d) {
  std::vector<std::string> parts;
  if (!d.other_vertex_properties.empty()) parts.push_back("vertex:" + join(d.other_vertex_properties, ","));
  if (!d.other_elements.empty()) parts.push_back("elements:" + join(d.other_elements, ","));
  if (d.vertex_records_misread)
    parts.push_back("vertex records probably misread: " + std::to_string(d.far_vertices) + " far vertices");
  if (d.intersections_capped)
    parts.push_back("intersections not counted: more than " + std::to_string(d.intersection_cap) +
                    " face pairs overlap (a triangle soup)");
  return join(parts, " ");
}

std::string lower(const char* s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// An STL or OBJ input is named by its format ("stl", "obj"): the encoding read is its spill's.
std::string encoding(const FileDiagnosis& d) {
  return d.read.converted_from ? lower(d.read.converted_from) : std::string(to_string(d.format));
}

// One column of the table and the CSV: its CSV/JSON name, its short header in the people's table
// (kept together so the two cannot drift apart), and how to render a diagnosis.
struct Column {
  const char* name;
  const char* table;
  std::string (*value)(const FileDiagnosis&);
};

#define GRAVIFIX_COUNT(NAME, TABLE, EXPR) \
  Column { NAME, TABLE, [](const FileDiagnosis& d) { return std::to_string(EXPR); } }

const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"encoding", "enc", [](const FileDiagnosis& d) { return encoding(d); }},
      GRAVIFIX_COUNT("vertices", "V", d.header_vertices),
      GRAVIFIX_COUNT("faces", "F", d.header_faces),
      {"colour", "col", [](const FileDiagnosis& d) { return std::string(d.has_colors ? "yes" : "no"); }},
      {"point_cloud", "pc", [](const FileDiagnosis& d) { return std::string(d.point_cloud ? "yes" : "no"); }},
      GRAVIFIX_COUNT("triangles", "tris", d.mesh.faces),
      GRAVIFIX_COUNT("shells", "shells", d.mesh.shells),
      GRAVIFIX_COUNT("welded_shells", "wshells", d.mesh.welded_shells),
      GRAVIFIX_COUNT("boundary_loops", "loops", d.mesh.boundary_loops),
      GRAVIFIX_COUNT("boundary_edges", "bndE", d.mesh.boundary_edges),
      GRAVIFIX_COUNT("nonmanifold_edges", "nmE", d.mesh.nonmanifold_edges),
      GRAVIFIX_COUNT("nonmanifold_vertices", "nmV", d.mesh.nonmanifold_vertices),
      GRAVIFIX_COUNT("inconsistent_edges", "flipE", d.mesh.inconsistent_edges),
      GRAVIFIX_COUNT("degenerate_faces", "degen", d.mesh.degenerate_faces),
      GRAVIFIX_COUNT("duplicate_vertices", "dupV", d.mesh.duplicate_vertices),
      GRAVIFIX_COUNT("duplicate_faces", "dupF", d.mesh.duplicate_faces),
      GRAVIFIX_COUNT("unreferenced_vertices", "unref", d.mesh.unreferenced_vertices),
      GRAVIFIX_COUNT("invalid_vertices", "badV", d.mesh.invalid_vertices),
      GRAVIFIX_COUNT("invalid_faces", "badF", d.read.invalid_faces),
      GRAVIFIX_COUNT("short_faces", "shortF", d.read.faces_too_short),
      GRAVIFIX_COUNT("polygons_triangulated", "polys", d.read.polygons_triangulated),
      {"intersecting_pairs", "isect",
       [](const FileDiagnosis& d) {
         if (!d.intersections_checked) return std::string("-");
         // Not counted: the search stopped at its cap (the `other` column says which).
         return d.intersections_capped ? std::string("capped") : std::to_string(d.intersecting_pairs);
       }},
      {"needs_cleaning", "fix?",
       [](const FileDiagnosis& d) { return std::string(d.point_cloud ? "-" : d.needs_cleaning() ? "yes" : "no"); }},
      {"seconds", "sec", [](const FileDiagnosis& d) { return fixed(d.total_seconds(), 3); }},
      {"other", "other", extras},
  };
  return c;
}

std::string short_encoding(const FileDiagnosis& d) {
  if (d.read.converted_from) return lower(d.read.converted_from);
  switch (d.format) {
    case PlyFormat::ascii: return "ascii";
    case PlyFormat::binary_little_endian: return "bin_le";
    case PlyFormat::binary_big_endian: return "bin_be";
  }
  return "?";
}

struct Totals {
  std::size_t files = 0, failed = 0, point_clouds = 0, many_shells = 0, need_cleaning = 0, clean = 0;
};

Totals totals(const std::vector<DiagnoseRow>& rows) {
  Totals t;
  for (const auto& r : rows) {
    ++t.files;
    if (!r.ok) {
      ++t.failed;
      continue;
    }
    const auto& d = r.diagnosis;
    if (d.point_cloud) ++t.point_clouds;
    else if (d.mesh.shells > 10) ++t.many_shells;
    else if (d.needs_cleaning()) ++t.need_cleaning;
    else ++t.clean;
  }
  return t;
}

}  // namespace

void print_table(std::ostream& out, const std::vector<DiagnoseRow>& rows, bool show_steps) {
  const auto& cols = columns();
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> head = {"file"};
  for (const Column& c : cols) head.push_back(c.table);
  cells.push_back(head);
  for (const auto& r : rows) {
    if (!r.ok) continue;
    std::vector<std::string> line = {r.path};
    for (std::size_t c = 0; c < cols.size(); ++c)
      line.push_back(c == 0 ? short_encoding(r.diagnosis) : cols[c].value(r.diagnosis));
    cells.push_back(line);
  }
  std::vector<std::size_t> width(head.size(), 0);
  for (const auto& line : cells)
    for (std::size_t c = 0; c < line.size(); ++c) width[c] = std::max(width[c], line[c].size());
  for (const auto& line : cells) {
    for (std::size_t c = 0; c < line.size(); ++c) {
      const bool last = c + 1 == line.size();
      if (c == 0 || last) out << std::left << std::setw(last ? 0 : static_cast<int>(width[c])) << line[c];
      else out << std::right << std::setw(static_cast<int>(width[c])) << line[c];
      if (!last) out << "  ";
    }
    out << "\n";
  }
  for (const auto& r : rows)
    if (!r.ok) out << "ERROR " << r.error << "\n";
  if (show_steps) {
    out << "\nsteps (seconds):\n";
    for (const auto& r : rows) {
      if (!r.ok) continue;
      out << "  " << r.path << ":";
      for (const auto& s : r.diagnosis.timings) out << "  " << s.step << " " << fixed(s.seconds, 3);
      out << "\n";
    }
  }
  if (rows.size() > 1) {
    Totals t = totals(rows);
    out << "\ntotals: " << t.files << " files, " << t.failed << " unreadable, " << t.point_clouds
        << " point clouds, " << t.many_shells << " meshes with more than 10 shells, " << t.need_cleaning
        << " meshes needing cleaning, " << t.clean << " clean meshes\n";
  }
}

void print_json(std::ostream& out, const std::vector<DiagnoseRow>& rows) {
  out << "{\n  \"files\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    out << "    {\"file\": " << json_string(r.path) << ", \"ok\": " << (r.ok ? "true" : "false");
    if (!r.ok) {
      out << ", \"error\": " << json_string(r.error) << "}";
    } else {
      const auto& d = r.diagnosis;
      for (const auto& c : columns()) {
        if (std::string(c.name) == "other") continue;
        const std::string v = c.value(d);
        const bool numeric = !v.empty() && (std::isdigit(static_cast<unsigned char>(v[0])) != 0);
        const bool boolean = v == "yes" || v == "no";
        out << ", " << json_string(c.name) << ": ";
        if (boolean) out << (v == "yes" ? "true" : "false");
        else if (numeric) out << v;
        else if (v == "-" || v == "capped") out << "null";
        else out << json_string(v);
      }
      out << ", \"normals\": " << (d.has_normals ? "true" : "false");
      out << ", \"double_precision\": " << (d.double_precision ? "true" : "false");
      out << ", \"euler_characteristic\": " << d.mesh.euler_characteristic;
      out << ", \"repeated_index_faces\": " << d.mesh.repeated_index_faces;
      out << ", \"area\": " << d.mesh.area << ", \"bbox_diagonal\": " << d.mesh.bbox_diagonal;
      if (d.intersections_checked)
        out << ", \"intersection_candidates\": " << d.intersection_candidates
            << ", \"intersection_candidate_cap\": " << d.intersection_cap
            << ", \"intersections_capped\": " << (d.intersections_capped ? "true" : "false");
      out << ", \"far_vertices\": " << d.far_vertices
          << ", \"vertex_records_misread\": " << (d.vertex_records_misread ? "true" : "false");
      out << ", \"other_vertex_properties\": [";
      for (std::size_t k = 0; k < d.other_vertex_properties.size(); ++k)
        out << (k ? ", " : "") << json_string(d.other_vertex_properties[k]);
      out << "], \"other_elements\": [";
      for (std::size_t k = 0; k < d.other_elements.size(); ++k)
        out << (k ? ", " : "") << json_string(d.other_elements[k]);
      out << "], \"steps\": [";
      for (std::size_t k = 0; k < d.timings.size(); ++k)
        out << (k ? ", " : "") << "{\"step\": " << json_string(d.timings[k].step)
            << ", \"seconds\": " << fixed(d.timings[k].seconds, 6) << "}";
      out << "]}";
    }
    out << (i + 1 < rows.size() ? ",\n" : "\n");
  }
  Totals t = totals(rows);
  out << "  ],\n  \"totals\": {\"files\": " << t.files << ", \"unreadable\": " << t.failed
      << ", \"point_clouds\": " << t.point_clouds << ", \"more_than_10_shells\": " << t.many_shells
      << ", \"need_cleaning\": " << t.need_cleaning << ", \"clean\": " << t.clean << "}\n}\n";
}

void print_csv(std::ostream& out, const std::vector<DiagnoseRow>& rows) {
  auto quote = [](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  };
  out << "file,ok,error";
  for (const auto& c : columns()) out << "," << c.name;
  out << "\n";
  for (const auto& r : rows) {
    out << quote(r.path) << "," << (r.ok ? "yes" : "no") << "," << quote(r.error);
    for (const auto& c : columns()) out << "," << (r.ok ? quote(c.value(r.diagnosis)) : "");
    out << "\n";
  }
}

}  // namespace gravifix::cli
