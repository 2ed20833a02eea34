#include "run_report.hpp"

#include <sys/resource.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include <tbb/parallel_for.h>

#include "../mesh/status_string.hpp"
#include "../mesh/surface_distance.hpp"
#include "../stream/atomic_write.hpp"
#include "core/errors.hpp"
#include "../stream/ply_reader.hpp"
#include "colour_map.hpp"
#include "heat_map.hpp"
#include "mesh_marks.hpp"
#include "png_file.hpp"
#include "render.hpp"
#include "run_log.hpp"
#include "streamed_distance.hpp"
#include "svg_charts.hpp"

namespace gravifix::report {
namespace fs = std::filesystem;
namespace {

// Distinct hues, none of them near a terracotta or a viridis colour.
const Rgb kNonManifoldColour{255, 140, 0}, kIntersectingColour{224, 0, 224}, kDegenerateColour{0, 170, 255};
const Rgb kFilledColour{40, 200, 60}, kRimColour{20, 40, 255};
constexpr int kThumbWidth = 256, kThumbHeight = 192;

const std::map<std::string, std::string>& status_meanings() {
  static const std::map<std::string, std::string> m = {
      {"v", "vertices"},
      {"f", "faces (triangles)"},
      {"shells", "connected components"},
      {"loops", "boundary loops (holes and open rims)"},
      {"nme", "non-manifold edges (more than two faces)"},
      {"nmv", "non-manifold vertices (more than one fan)"},
      {"deg", "degenerate faces (repeated index or zero area)"},
      {"dupv", "duplicate vertices (identical coordinates)"},
      {"dupf", "duplicate faces (same vertex set)"},
      {"si", "self-intersecting face pairs (exact)"},
      {"flip", "inconsistently oriented edges"},
      {"native", "native boundary edges still boundary / tagged"},
      {"filled", "holes made by cleaning and filled"},
      {"dropped", "components removed"},
      {"iter", "iterations of the clean loop"},
      {"result", "clean: every check passed; partial: the log lists what remains"}};
  return m;
}

std::string fmt(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

std::string count_text(uint64_t n) {
  std::string s = std::to_string(n);
  for (int i = int(s.size()) - 3; i > 0; i -= 3) s.insert(std::size_t(i), ",");
  return s;
}

std::string mib(uint64_t bytes) { return fmt("%.0f MiB", double(bytes) / double(1 << 20)); }

// The faces of class `c`, when few enough to ring each one (more would cover the picture).
std::vector<uint32_t> faces_of(const std::vector<uint8_t>& face_class, uint8_t c) {
  std::vector<uint32_t> out;
  for (std::size_t f = 0; f < face_class.size(); ++f)
    if (face_class[f] == c) out.push_back(uint32_t(f));
  if (out.size() > 2000) out.clear();
  return out;
}

uint64_t header_faces(const std::string& path) {
  const PlyHeader h = read_ply_header(path);
  const PlyElement* f = h.element("face");
  return f ? f->count : 0;
}

struct Picture {
  std::string file;  // relative to the page
  std::string caption;
};

struct Section {
  std::string title, intro_html;
  std::vector<Picture> pictures;
};

class Reporter {
 public:
  Reporter(const std::string& log_path, const RunReportOptions& o)
      : opt_(o), log_(read_run_log(log_path)), dir_(fs::path(log_path).parent_path()) {
    if (dir_.empty()) dir_ = ".";
    pic_dir_ = dir_ / "report";
  }

  RunReport run() {
    const auto t0 = std::chrono::steady_clock::now();
    std::error_code ec;
    fs::create_directories(pic_dir_, ec);
    if (ec) throw IoError(pic_dir_.string() + ": cannot create the pictures' folder: " + ec.message());
    auto step = [&](const char* name, auto&& work) {
      const auto t = std::chrono::steady_clock::now();
      work();
      rusage ru{};
      getrusage(RUSAGE_SELF, &ru);
      r_.timings.push_back({name, std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(),
                            uint64_t(ru.ru_maxrss) * 1024});
    };
    // The clean mesh first (it sets the views) and freed before the input is loaded: one mesh in
    // memory at a time. The input's section still comes first on the page.
    step("load clean", [&] { load_reference(); });
    step("clean", [&] { clean_section(); });
    clean_.reset();
    step("input", [&] { input_section(); });
    std::rotate(sections_.begin(), sections_.end() - 1, sections_.end());
    step("levels", [&] { level_sections(); });
    step("page", [&] {
      write_views();
      r_.html_path = (dir_ / (log_.stem + "_report.html")).string();
      r_.notes = notes_;
      write_text_atomic(r_.html_path, page());
    });
    r_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r_;
  }

 private:
  // The clean mesh when it fits the cap, else the finest level: it sets the views of every picture.
  void load_reference() {
    clean_path_ = (dir_ / (log_.stem + "_clean.ply")).string();
    if (!fs::is_regular_file(clean_path_)) throw IoError(clean_path_ + ": the run's clean mesh is missing");
    const uint64_t faces = header_faces(clean_path_);
    if (faces <= opt_.max_faces_in_core) {
      clean_ = std::make_unique<IndexedMesh>(read_ply(clean_path_).mesh);
      reference_is_clean_ = true;
    } else if (!log_.levels.empty()) {
      const LogLevel& finest = log_.levels.front();
      clean_ = std::make_unique<IndexedMesh>(read_ply(level_path(finest)).mesh);
      notes_.push_back("The clean mesh has " + count_text(faces) + " faces, more than the report loads (" +
                       count_text(opt_.max_faces_in_core) + "): the " + finest.name +
                       " level is drawn in its place (the heat maps read the clean mesh in blocks).");
    } else {
      throw InputError(clean_path_ + ": " + count_text(faces) + " faces, more than the report loads, and no level to draw instead");
    }
    views_ = principal_views(*clean_, opt_.width, opt_.height);
    thumb_views_ = principal_views(*clean_, kThumbWidth, kThumbHeight);
    diagonal_ = surface_diagonal(*clean_);
  }

  std::string level_path(const LogLevel& l) const {
    const std::string p = (dir_ / l.file).string();
    if (l.file.empty() || !fs::is_regular_file(p)) throw IoError(p + ": the run's " + l.name + " level is missing");
    return p;
  }

  // The picture is kept until flush(): the PNGs of a section are compressed in parallel (zlib
  // is serial per picture, and a section's three pictures are ready together).
  std::string save(Image img, const std::string& what) {
    const std::string name = log_.stem + "_" + what + ".png";
    pending_.emplace_back((pic_dir_ / name).string(), std::move(img));
    r_.pictures.push_back((pic_dir_ / name).string());
    return "report/" + name;
  }

  void flush() {
    tbb::parallel_for(std::size_t(0), pending_.size(), [&](std::size_t i) { write_png(pending_[i].first, pending_[i].second); });
    pending_.clear();
  }

  std::string input_path() const {
    if (!opt_.input.empty()) return opt_.input;
    if (log_.input.empty()) return {};
    if (fs::path(log_.input).is_absolute() || fs::is_regular_file(log_.input)) return log_.input;
    const fs::path beside = dir_ / fs::path(log_.input).filename();
    return fs::is_regular_file(beside) ? beside.string() : log_.input;
  }

  void input_section() {
    Section s;
    s.title = "Input, defects marked";
    const std::string path = input_path();
    if (path.empty() || !fs::is_regular_file(path)) {
      s.intro_html = "<p class=\"note\">The input " + html_escape(path.empty() ? "(not named in the log)" : path) +
                     " is not there any more: it is not drawn (give it with <code>--input</code>).</p>";
      notes_.push_back("input not found: " + (path.empty() ? std::string("not named in the log") : path));
      sections_.push_back(s);
      return;
    }
    const uint64_t faces = header_faces(path);
    if (faces > opt_.max_faces_in_core) {
      s.intro_html = "<p class=\"note\">The input has " + count_text(faces) + " faces, more than the report loads (" +
                     count_text(opt_.max_faces_in_core) + "): it is not drawn; its defects are counted in the status table.</p>";
      notes_.push_back("input not drawn: " + count_text(faces) + " faces");
      sections_.push_back(s);
      return;
    }
    const IndexedMesh in = read_ply(path).mesh;
    const DefectFaces d = find_defect_faces(in);
    Paint paint;
    paint.face_class = &d.face_class;
    paint.palette = {kNonManifoldColour, kIntersectingColour, kDegenerateColour};
    RenderScene scene(in);
    for (const View& v : views_) {
      const Hits h = scene.trace(v, opt_.width, opt_.height);
      Image img = shade(h, in, v, paint);
      // Defects are a few faces among thousands: their edges are drawn too, so they show at any
      // size, and a degenerate face (no area for a ray to hit) shows at all.
      draw_edges(img, h, v, in, class_edges(in, d.face_class, kNonManifold), kNonManifoldColour);
      draw_edges(img, h, v, in, class_edges(in, d.face_class, kIntersecting), kIntersectingColour);
      draw_edges(img, h, v, in, class_edges(in, d.face_class, kDegenerate), kDegenerateColour);
      for (uint8_t c : {kNonManifold, kIntersecting, kDegenerate})
        draw_face_rings(img, h, v, in, faces_of(d.face_class, c), paint.palette[c - 1]);
      s.pictures.push_back({save(std::move(img), "input_" + v.name), v.name});
    }
    flush();
    s.intro_html = "<p>" + html_escape(path) + ": " + count_text(in.vertex_count()) + " vertices, " +
                   count_text(in.face_count()) + " faces. " + swatch(kNonManifoldColour) + " non-manifold (" +
                   count_text(d.nonmanifold) + " faces) " + swatch(kIntersectingColour) + " self-intersecting (" +
                   count_text(d.intersecting) + " faces) " + swatch(kDegenerateColour) + " degenerate (" +
                   count_text(d.degenerate) + " faces, drawn as lines: they have no area); each ringed (up to 2,000 per kind)</p>";
    sections_.push_back(s);
  }

  static std::string swatch(Rgb c) { return "<span class=\"sw\" style=\"background:" + hex(c) + "\"></span>"; }

  void clean_section() {
    Section s;
    const IndexedMesh& m = *clean_;
    s.title = reference_is_clean_ ? "Clean mesh" : "Clean mesh (the finest level in its place)";
    std::vector<uint8_t> filled(m.face_count(), 0);
    uint64_t n_filled = 0;
    for (std::size_t f = 0; f < m.face_flags.size() && f < filled.size(); ++f)
      if (m.face_flags[f] & 1) filled[f] = 1, ++n_filled;
    const auto rims = boundary_edges(m);
    Paint paint;
    paint.face_class = &filled;
    paint.palette = {kFilledColour};
    RenderScene scene(m);
    for (const View& v : views_) {
      const Hits h = scene.trace(v, opt_.width, opt_.height);
      Image img = shade(h, m, v, paint);
      draw_edges(img, h, v, m, rims, kRimColour);
      draw_face_rings(img, h, v, m, faces_of(filled, 1), kFilledColour);
      s.pictures.push_back({save(std::move(img), "clean_" + v.name), v.name});
    }
    const Hits th = scene.trace(thumb_views_[0], kThumbWidth, kThumbHeight);
    save(shade(th, m, thumb_views_[0], paint), "thumb");
    flush();
    s.intro_html = "<p>" + count_text(m.vertex_count()) + " vertices, " + count_text(m.face_count()) +
                   " faces, in its vertex colours. " + swatch(kFilledColour) + " faces made by hole filling (" +
                   count_text(n_filled) + ", where removed defects left holes; ringed) " + swatch(kRimColour) +
                   " native hole rims (" + count_text(rims.size()) + " boundary edges)</p>";
    sections_.push_back(s);
  }

  // Each level shaded, then its heat map: the hit points of every level's pictures are measured
  // against the clean file in one streamed pass (src/report/streamed_distance), so neither the
  // clean mesh nor two levels are ever in memory at once.
  struct HeatView {
    std::vector<float> light;        // pixel_light, NaN for the background
    std::vector<uint32_t> pixel_of;  // the pixel of each of its points
    std::size_t first = 0;           // its first point in the pass
  };
  struct HeatLevel {
    const LogLevel* level = nullptr;
    std::size_t section = 0;  // its place among sections_, filled after the pass
    std::vector<HeatView> views;
  };

  void level_sections() {
    std::vector<double> points, bounds;  // every heat picture's hit points; their corner bounds
    std::vector<HeatLevel> heat;
    for (const LogLevel& l : log_.levels) {
      const IndexedMesh m = read_ply(level_path(l)).mesh;
      RenderScene scene(m);
      Section shaded;
      shaded.title = "Level " + l.name;
      shaded.intro_html = "<p>" + count_text(m.vertex_count()) + " vertices, " + count_text(m.face_count()) + " faces" +
                          (l.repaired ? " (repaired by the clean loop)" : "") + ".</p>";
      HeatLevel h;
      h.level = &l;
      for (const View& v : views_) {
        const Hits hits = scene.trace(v, opt_.width, opt_.height);
        shaded.pictures.push_back({save(shade(hits, m, v, Paint{}), "level_" + l.name + "_" + v.name), v.name});
        HeatView hv;
        hv.light = pixel_light(hits, m, v, kHeatAmbient);
        hv.first = points.size() / 3;
        const std::vector<double> p = hit_points(hits, m, &hv.pixel_of);
        points.insert(points.end(), p.begin(), p.end());
        const std::vector<double> b = corner_bounds(hits, m);
        bounds.insert(bounds.end(), b.begin(), b.end());
        h.views.push_back(std::move(hv));
      }
      sections_.push_back(shaded);
      flush();
      sections_.emplace_back();
      h.section = sections_.size() - 1;
      heat.push_back(std::move(h));
    }
    if (heat.empty()) return;
    const FileDistances fd = distances_to_file_surface(clean_path_, points, dir_.string(), 500000, &bounds);
    diagonal_ = fd.diagonal;
    const std::size_t pixels = std::size_t(opt_.width) * std::size_t(opt_.height);
    for (HeatLevel& h : heat) {
      std::vector<PixelDistances> d;
      double top = 0;
      for (const HeatView& hv : h.views) {
        const std::vector<double> mine(fd.distance.begin() + std::ptrdiff_t(hv.first),
                                       fd.distance.begin() + std::ptrdiff_t(hv.first + hv.pixel_of.size()));
        d.push_back(pixel_distances(pixels, opt_.width, hv.pixel_of, mine));
        top = std::max(top, d.back().max);
      }
      const double scale = heat_scale(top, diagonal_);
      Section& sec = sections_[h.section];
      const LogLevel& l = *h.level;
      sec.title = "Level " + l.name + ": distance to the clean mesh";
      std::string where;
      for (std::size_t i = 0; i < views_.size(); ++i) {
        sec.pictures.push_back({save(heat_picture(h.views[i].light, opt_.width, opt_.height, d[i], scale),
                                     "error_" + l.name + "_" + views_[i].name),
                                views_[i].name});
        if (where.empty() && d[i].max_x >= 0 && d[i].max >= scale) where = views_[i].name;
      }
      sec.intro_html = "<p>Each pixel: the distance from the point of the level it shows to the clean surface. "
                       "Largest in these pictures: " + fmt("%.4g", top) + " (" +
                       fmt("%.4f", diagonal_ > 0 ? 100 * top / diagonal_ : 0) + " % of the diagonal)" +
                       (where.empty() ? std::string(", under the map's floor of 0.0001 %: nothing is marked")
                                      : ", ringed in red in the " + where + " view") +
                       "; the log's symmetric Hausdorff distance, over every sample: " +
                       (l.max_error_percent >= 0 ? fmt("%.4f", l.max_error_percent) + " %" : std::string("not measured")) +
                       ".</p>" + colour_bar_svg(scale, diagonal_);
      flush();
    }
  }

  void write_views() {
    std::string j = "{\"width\": " + std::to_string(opt_.width) + ", \"height\": " + std::to_string(opt_.height) +
                    ", \"shading\": \"flat Lambert, two-sided, ambient 0.3 (heat maps 0.55)\", \"views\": [";
    for (std::size_t i = 0; i < views_.size(); ++i) j += (i ? ",\n  " : "\n  ") + view_json(views_[i]);
    j += "]}\n";
    views_json_ = j;
    write_text_atomic((pic_dir_ / (log_.stem + "_views.json")).string(), j);
  }

  std::string status_table() const {
    std::ostringstream s;
    s << "<table><tr><th>field</th><th>input</th><th>output</th><th>meaning</th></tr>";
    try {
      const StatusString st = parse_status_string(log_.status);
      for (const StatusField& f : st.fields) {
        std::string in = f.value, out;
        const auto gt = f.value.find('>');
        if (gt != std::string::npos) in = f.value.substr(0, gt), out = f.value.substr(gt + 1);
        auto it = status_meanings().find(f.key);
        std::string meaning = it != status_meanings().end() ? it->second : "";
        if (f.key.size() > 1 && f.key[0] == 'l' && it == status_meanings().end())
          meaning = "level: vertices / faces / max error in % of the diagonal (/r: repaired)";
        const bool changed = !out.empty() && in != out;
        s << "<tr" << (changed ? " class=\"chg\"" : "") << "><td><code>" << html_escape(f.key) << "</code></td>";
        // A count or word that is not a before/after pair spans both columns.
        if (gt == std::string::npos) s << "<td colspan=\"2\">" << html_escape(in) << "</td>";
        else s << "<td>" << html_escape(in) << "</td><td>" << html_escape(out) << "</td>";
        s << "<td>" << html_escape(meaning) << "</td></tr>";
      }
    } catch (const StatusParseError& e) {
      s << "<tr><td colspan=\"4\">the status string does not parse: " << html_escape(e.what()) << "</td></tr>";
    }
    s << "</table>";
    return s.str();
  }

  // The stages' times; the per-cluster lines are inside "clusters", and "clean" sums clusters and band.
  std::string timing_chart() const {
    std::vector<std::string> labels;
    std::vector<double> values;
    for (const LogStage& st : log_.stages)
      if (st.routine != "cluster" && st.routine != "clean" && st.routine != "run")
        labels.push_back(st.routine), values.push_back(st.seconds);
    return bar_chart_svg(labels, values, "%.2f s");
  }

  std::string memory_table() const {
    bool stage_peaks = false;
    for (const LogStage& st : log_.stages) stage_peaks |= st.stage_peak_rss_bytes > 0;
    std::ostringstream s;
    s << "<table><tr><th>stage</th><th>peak RSS so far</th>"
      << (stage_peaks ? "<th>the stage's own peak</th>" : "") << "</tr>";
    for (const LogStage& st : log_.stages) {
      if (st.routine == "cluster") continue;
      s << "<tr><td>" << html_escape(st.routine) << "</td><td>" << mib(st.peak_rss_bytes) << "</td>";
      if (stage_peaks) s << "<td>" << (st.stage_peak_rss_bytes ? mib(st.stage_peak_rss_bytes) : "") << "</td>";
      s << "</tr>";
    }
    s << "</table>";
    if (!stage_peaks)
      s << "<p class=\"note\">Each stage's own peak is logged when the run had <code>GRAVIFIX_STAGE_PEAKS=1</code>.</p>";
    return s.str();
  }

  std::string level_table() const {
    std::ostringstream s;
    s << "<table><tr><th>level</th><th>vertices</th><th>faces</th><th>max error</th><th>mean error</th>"
         "<th>repaired</th><th>checks</th></tr>";
    auto err = [&](double pct) {
      if (pct < 0) return std::string("not measured");
      return fmt("%.4f %%", pct) + " (" + fmt("%.4g", pct / 100 * diagonal_) + ")";
    };
    for (const LogLevel& l : log_.levels)
      s << "<tr><td>" << html_escape(l.name) << "</td><td>" << count_text(l.vertices) << "</td><td>"
        << count_text(l.faces) << "</td><td>" << err(l.max_error_percent) << "</td><td>" << err(l.mean_error_percent)
        << "</td><td>" << (l.repaired ? "yes" : "no") << "</td><td>" << (l.clean ? "passed" : "failed") << "</td></tr>";
    s << "</table><p>Errors: symmetric Hausdorff and mean distance to the clean mesh, in % of its bounding-box "
         "diagonal (" << fmt("%.4g", diagonal_) << ") and in the scan's units.</p>";
    return s.str();
  }

  std::string page() const {
    std::ostringstream s;
    s << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>gravifix report: "
      << html_escape(log_.stem) << "</title><style>"
         "body{font-family:sans-serif;margin:1.5em;color:#222;max-width:1600px}"
         "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}"
         "tr.chg td{background:#fff6e0}.pics{display:flex;flex-wrap:wrap;gap:8px}figure{margin:0;width:520px;max-width:100%}"
         "figure img{width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:12px;color:#555}"
         "pre{white-space:pre-wrap;word-break:break-all}"
         ".sw{display:inline-block;width:12px;height:12px;border:1px solid #444;margin:0 3px 0 10px}"
         ".note{color:#8a4b00}code{background:#f3f3f3;word-break:break-all}"
         "</style></head><body>\n";
    s << "<h1>" << html_escape(log_.stem) << "</h1><p><code>" << html_escape(log_.status) << "</code></p><p>Run: "
      << fmt("%.2f", log_.seconds) << " s, peak RSS " << mib(log_.peak_rss_bytes) << ".</p>\n";
    for (const std::string& n : notes_) s << "<p class=\"note\">" << html_escape(n) << "</p>\n";
    s << "<h2>Status</h2>" << status_table() << "\n<h2>Levels</h2>" << level_table() << "\n";
    for (const Section& sec : sections_) {
      s << "<h2>" << html_escape(sec.title) << "</h2>" << sec.intro_html << "<div class=\"pics\">";
      for (const Picture& p : sec.pictures)
        s << "<figure><img src=\"" << html_escape(p.file) << "\" alt=\"" << html_escape(sec.title + ", " + p.caption)
          << "\" width=\"" << opt_.width << "\" height=\"" << opt_.height << "\"><figcaption>" << html_escape(p.caption)
          << "</figcaption></figure>";
      s << "</div>\n";
    }
    s << "<h2>Time per stage</h2>" << timing_chart() << "\n<h2>Memory per stage</h2>" << memory_table()
      << "\n<h2>Cameras</h2><p>Orthographic, one ray per pixel (Embree), from the principal axes of the "
      << (reference_is_clean_ ? "clean mesh" : "finest level") << " (also in <code>report/" << html_escape(log_.stem)
      << "_views.json</code>):</p><pre>" << html_escape(views_json_) << "</pre>\n</body></html>\n";
    return s.str();
  }

  RunReportOptions opt_;
  RunLog log_;
  fs::path dir_, pic_dir_;
  std::string clean_path_;
  std::unique_ptr<IndexedMesh> clean_;
  bool reference_is_clean_ = false;
  double diagonal_ = 0;
  std::vector<View> views_, thumb_views_;
  std::vector<Section> sections_;
  std::vector<std::string> notes_;
  std::vector<std::pair<std::string, Image>> pending_;  // pictures made, not yet written (flush)
  std::string views_json_;
  RunReport r_;
};

}  // namespace

RunReport write_run_report(const std::string& log_path, const RunReportOptions& options) {
  return Reporter(log_path, options).run();
}

}  // namespace gravifix::report
