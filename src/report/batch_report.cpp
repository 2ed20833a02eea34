#include "batch_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include "../mesh/status_string.hpp"
#include "../stream/atomic_write.hpp"
#include "core/errors.hpp"
#include "run_log.hpp"
#include "svg_charts.hpp"

namespace gravifix::report {
namespace fs = std::filesystem;
namespace {

std::string fmt(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

// Sorting and filtering: a click on a header sorts by its column (numbers by value, from the
// cell's data-v; again: the other way), the select keeps the rows of one outcome.
const char* kScript = R"JS(
(function () {
  var table = document.getElementById('models');
  var body = table.tBodies[0];
  var state = {col: -1, dir: 1};
  function key(row, col) {
    var c = row.cells[col];
    var v = c.getAttribute('data-v');
    if (v === null) v = c.textContent;
    var n = parseFloat(v);
    return (v !== '' && !isNaN(n) && isFinite(v)) ? n : v.toLowerCase();
  }
  function sortBy(col) {
    state.dir = state.col === col ? -state.dir : 1;
    state.col = col;
    var rows = Array.prototype.slice.call(body.rows);
    // Numbers before words before empty cells, whichever the direction: a consistent order.
    function rank(x) { return typeof x === 'number' ? 0 : x === '' ? 2 : 1; }
    rows.sort(function (a, b) {
      var x = key(a, col), y = key(b, col);
      if (rank(x) !== rank(y)) return rank(x) - rank(y);
      return (x < y ? -1 : x > y ? 1 : 0) * state.dir;
    });
    rows.forEach(function (r) { body.appendChild(r); });
    var ths = table.tHead.rows[0].cells;
    for (var i = 0; i < ths.length; i++)
      ths[i].setAttribute('aria-sort', i === col ? (state.dir > 0 ? 'ascending' : 'descending') : 'none');
  }
  var ths = table.tHead.rows[0].cells;
  for (var i = 0; i < ths.length; i++)
    ths[i].addEventListener('click', (function (c) { return function () { sortBy(c); }; })(i));
  var filter = document.getElementById('outcome');
  filter.addEventListener('change', function () {
    Array.prototype.forEach.call(body.rows, function (r) {
      r.style.display = (filter.value === '' || r.getAttribute('data-outcome') === filter.value) ? '' : 'none';
    });
  });
})();
)JS";

struct Model {
  std::map<std::string, std::string> col;
  fs::path folder;
  std::string stem;
  std::optional<RunLog> log;
  bool page = false, thumb = false;
};

std::string cell(const std::string& text, const std::string& sort_value = {}, bool sortable_value = false) {
  return std::string("<td") + (sortable_value ? " data-v=\"" + html_escape(sort_value) + "\"" : "") + ">" + text + "</td>";
}

std::string before_after(const StatusString* st, const std::string& key, bool after) {
  if (!st) return {};
  try {
    const auto ba = st->before_after(key);
    return std::to_string(after ? ba.second : ba.first);
  } catch (const std::exception&) {
    return {};
  }
}

// The summary's rows as models, with their logs, pages and thumbnails where they exist.
std::vector<Model> read_models(const fs::path& out, const std::vector<std::string>& header,
                               const std::vector<std::vector<std::string>>& rows) {
  for (const char* need : {"path", "outcome"})
    if (std::find(header.begin(), header.end(), need) == header.end())
      throw InputError((out / "summary.csv").string() + ": no column \"" + need + "\"");
  std::vector<Model> models;
  for (const auto& r : rows) {
    Model m;
    for (std::size_t i = 0; i < header.size() && i < r.size(); ++i) m.col[header[i]] = r[i];
    const fs::path rel(m.col["path"]);
    m.folder = out / rel.parent_path() / rel.stem();
    m.stem = rel.stem().string();
    const fs::path log = m.folder / (m.stem + ".log.jsonl");
    if (m.col["outcome"] == "done" && fs::is_regular_file(log)) {
      try {
        m.log = read_run_log(log.string());
      } catch (const InputError&) {
        // A damaged log: the row keeps the summary's figures, the charts leave the model out.
      }
    }
    m.page = fs::is_regular_file(m.folder / (m.stem + "_report.html"));
    m.thumb = fs::is_regular_file(m.folder / "report" / (m.stem + "_thumb.png"));
    models.push_back(std::move(m));
  }
  return models;
}

// The collection's performance from the logs: time and peak memory against faces, time per
// stage summed, the outcome counts.
struct Collection {
  ScatterSeries time{"run time (s)", "#3e7cb1", {}, {}, {}}, memory{"peak memory (MiB)", "#d1495b", {}, {}, {}};
  std::vector<std::string> stage_names;
  std::vector<double> stage_values;
  std::map<std::string, int> outcomes;
};

Collection collection_figures(const std::vector<Model>& models) {
  Collection c;
  std::map<std::string, double> stage_sum;
  for (const Model& m : models) {
    ++c.outcomes[m.col.at("outcome") + (m.col.count("cause") && !m.col.at("cause").empty() ? " (" + m.col.at("cause") + ")" : "")];
    if (!m.log) continue;
    double faces = 0;
    try {
      faces = double(parse_status_string(m.log->status).before_after("f").first);
    } catch (const std::exception&) {
    }
    c.time.x.push_back(faces), c.time.y.push_back(m.log->seconds), c.time.labels.push_back(m.col.at("path"));
    c.memory.x.push_back(faces), c.memory.y.push_back(double(m.log->peak_rss_bytes) / double(1 << 20));
    c.memory.labels.push_back(m.col.at("path"));
    for (const LogStage& st : m.log->stages) {
      if (st.routine == "cluster" || st.routine == "clean" || st.routine == "run") continue;
      if (!stage_sum.count(st.routine)) c.stage_names.push_back(st.routine);
      stage_sum[st.routine] += st.seconds;
    }
  }
  for (const auto& n : c.stage_names) c.stage_values.push_back(stage_sum[n]);
  return c;
}

// Each model's parsed status string (none when absent or unreadable), and the status fields of
// levels in the order first seen: one error column each.
std::vector<std::optional<StatusString>> statuses(const std::vector<Model>& models, std::vector<std::string>& level_keys) {
  std::vector<std::optional<StatusString>> status(models.size());
  for (std::size_t i = 0; i < models.size(); ++i) {
    auto it = models[i].col.find("status");
    if (it == models[i].col.end() || it->second.empty()) continue;
    try {
      status[i] = parse_status_string(it->second);
      bool past_result = false;
      for (const StatusField& f : status[i]->fields) {
        if (past_result && std::find(level_keys.begin(), level_keys.end(), f.key) == level_keys.end())
          level_keys.push_back(f.key);
        past_result |= f.key == "result";
      }
    } catch (const StatusParseError&) {
    }
  }
  return status;
}

// The page up to the models' table: style, outcome counts, the performance charts, the filter.
void write_head(std::ostream& s, const std::vector<Model>& models, const Collection& c) {
  s << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>gravifix batch report</title><style>"
       "body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:middle}"
       "th{cursor:pointer;background:#f0f0f0}th[aria-sort=ascending]::after{content:' \\25B2'}"
       "th[aria-sort=descending]::after{content:' \\25BC'}.charts{display:flex;flex-wrap:wrap;gap:24px}"
       "tr.failed td{background:#fde8e8}tr.skipped td{color:#777}img{display:block}"
       "</style></head><body>\n<h1>gravifix batch: " << models.size() << " models</h1>\n<h2>Outcomes</h2><table>";
  for (const auto& [k, n] : c.outcomes) s << "<tr><td>" << html_escape(k) << "</td><td>" << n << "</td></tr>";
  s << "</table>\n<h2>Performance</h2><p>From the logs of the " << c.time.x.size()
    << " models that ran; log axes, one point per model (hover for its name).</p><div class=\"charts\"><div><h3>Time and "
       "peak memory against input faces</h3>"
    << scatter_log_svg({c.time, c.memory}, "input faces", "seconds / MiB") << "</div><div><h3>Time per stage, summed</h3>"
    << bar_chart_svg(c.stage_names, c.stage_values, "%.1f s") << "</div></div>\n";
  s << "<h2>Models</h2><p>Click a column's header to sort by it (again: the other way). Show <select id=\"outcome\">"
       "<option value=\"\">every outcome</option>";
  std::map<std::string, int> plain_outcomes;
  for (const Model& m : models) ++plain_outcomes[m.col.at("outcome")];
  for (const auto& [k, n] : plain_outcomes)
    s << "<option value=\"" << html_escape(k) << "\">" << html_escape(k) << " (" << n << ")</option>";
  s << "</select></p>\n";
}

// The value between the second and third '/' of a level field (vertices/faces/max error/...).
std::string level_error(const StatusString* st, const std::string& key) {
  if (!st) return {};
  try {
    const std::string v = st->get(key);
    const auto a = v.find('/'), b = a == std::string::npos ? a : v.find('/', a + 1);
    if (b != std::string::npos) return v.substr(b + 1, v.find('/', b + 1) - b - 1);
  } catch (const std::out_of_range&) {
  }
  return {};
}

// One model's row: thumbnail, name (linked to its page), outcome, cause, counts, level errors, time.
void write_row(std::ostream& s, const fs::path& out, const Model& m, const StatusString* st,
               const std::vector<std::string>& level_keys) {
  const std::string rel_folder = fs::relative(m.folder, out).generic_string();
  const std::string page = rel_folder + "/" + m.stem + "_report.html";
  const std::string outcome = m.col.at("outcome");
  s << "<tr class=\"" << html_escape(outcome) << "\" data-outcome=\"" << html_escape(outcome) << "\">";
  if (m.thumb) {
    const std::string img = "<img src=\"" + html_escape(rel_folder + "/report/" + m.stem + "_thumb.png") +
                            "\" width=\"128\" height=\"96\" alt=\"" + html_escape(m.col.at("path")) + "\">";
    s << cell(m.page ? "<a href=\"" + html_escape(page) + "\">" + img + "</a>" : img);
  } else {
    s << cell("");
  }
  const std::string name = html_escape(m.col.at("path"));
  s << cell(m.page ? "<a href=\"" + html_escape(page) + "\">" + name + "</a>" : name, m.col.at("path"), true);
  s << cell(html_escape(outcome));
  const std::string cause = m.col.count("cause") ? m.col.at("cause") : "";
  const std::string reason = m.col.count("reason") ? m.col.at("reason") : "";
  s << cell(reason.empty() ? html_escape(cause) : "<span title=\"" + html_escape(reason) + "\">" + html_escape(cause.empty() ? "?" : cause) + "</span>", cause, true);
  const std::string fin = st ? before_after(st, "f", false) : (m.col.count("faces") ? m.col.at("faces") : "");
  const std::string vin = st ? before_after(st, "v", false) : (m.col.count("vertices") ? m.col.at("vertices") : "");
  s << cell(html_escape(fin), fin, true) << cell(html_escape(before_after(st, "f", true)), before_after(st, "f", true), true)
    << cell(html_escape(vin), vin, true) << cell(html_escape(before_after(st, "v", true)), before_after(st, "v", true), true);
  for (const std::string& k : level_keys) {
    const std::string err = level_error(st, k);
    s << cell(html_escape(err), err, true);
  }
  const std::string secs = m.log ? fmt("%.2f", m.log->seconds) : (m.col.count("run_seconds") ? m.col.at("run_seconds") : "");
  const std::string peak = m.log ? fmt("%.0f", double(m.log->peak_rss_bytes) / double(1 << 20)) : "";
  s << cell(html_escape(secs), secs, true) << cell(html_escape(peak), peak, true) << "</tr>\n";
}

}  // namespace

std::string write_batch_report(const std::string& out_dir, const std::vector<std::string>& header,
                               const std::vector<std::vector<std::string>>& rows) {
  const fs::path out(out_dir);
  const std::vector<Model> models = read_models(out, header, rows);
  std::vector<std::string> level_keys;
  const std::vector<std::optional<StatusString>> status = statuses(models, level_keys);
  std::ostringstream s;
  write_head(s, models, collection_figures(models));
  s << "<table id=\"models\"><thead><tr><th>picture</th><th>model</th><th>outcome</th><th>cause</th>"
       "<th>faces in</th><th>faces out</th><th>vertices in</th><th>vertices out</th>";
  for (const std::string& k : level_keys) s << "<th>" << html_escape(k.substr(1)) << " max error %</th>";
  s << "<th>run s</th><th>peak MiB</th></tr></thead><tbody>\n";
  for (std::size_t i = 0; i < models.size(); ++i) write_row(s, out, models[i], status[i] ? &*status[i] : nullptr, level_keys);
  s << "</tbody></table>\n<script>" << kScript << "</script>\n</body></html>\n";
  const std::string path = (out / "report.html").string();
  write_text_atomic(path, s.str());
  return path;
}

}  // namespace gravifix::report
