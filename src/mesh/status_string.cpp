// The status string of a model: writing it from the counts and parsing it back.
#include "status_string.hpp"

#include <charconv>
#include <cstdio>

namespace gravifix {

namespace {

std::string arrow(uint64_t in, uint64_t out) { return std::to_string(in) + ">" + std::to_string(out); }

bool is_key_char(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; }
bool is_value_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '>' ||
         c == '/' || c == '.' || c == '-' || c == '+';
}

uint64_t parse_count(const std::string& s, const std::string& key) {
  uint64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size())
    throw std::invalid_argument("status field " + key + ": \"" + s + "\" is not a count");
  return v;
}

}  // namespace

const std::string& StatusString::get(const std::string& key) const {
  for (const auto& f : fields)
    if (f.key == key) return f.value;
  throw std::out_of_range("status string has no field " + key);
}

std::pair<uint64_t, uint64_t> StatusString::before_after(const std::string& key) const {
  const std::string& v = get(key);
  const auto gt = v.find('>');
  if (gt == std::string::npos) throw std::invalid_argument("status field " + key + " is not IN>OUT: " + v);
  return {parse_count(v.substr(0, gt), key), parse_count(v.substr(gt + 1), key)};
}

std::string StatusString::str() const {
  std::string s = version;
  for (const auto& f : fields) s += ";" + f.key + "=" + f.value;
  return s;
}

StatusString clean_status(const CleanLog& log) {
  const MeshDiagnosis& i = log.input;
  const MeshDiagnosis& o = log.output;
  StatusString s;
  auto add = [&](const char* k, std::string v) { s.fields.push_back({k, std::move(v)}); };
  add("v", arrow(i.vertices, o.vertices));
  add("f", arrow(i.faces, o.faces));
  add("shells", arrow(i.shells, o.shells));
  add("loops", arrow(i.boundary_loops, o.boundary_loops));
  add("nme", arrow(i.nonmanifold_edges, o.nonmanifold_edges));
  add("nmv", arrow(i.nonmanifold_vertices, o.nonmanifold_vertices));
  add("deg", arrow(i.degenerate_faces, o.degenerate_faces));
  add("dupv", arrow(i.duplicate_vertices, o.duplicate_vertices));
  add("dupf", arrow(i.duplicate_faces, o.duplicate_faces));
  add("si", arrow(log.input_intersecting_pairs, log.output_intersecting_pairs));
  add("flip", arrow(i.inconsistent_edges, o.inconsistent_edges));
  add("native", std::to_string(log.native_boundary_edges - log.native_edges_missing) + "/" +
                    std::to_string(log.native_boundary_edges));
  add("filled", std::to_string(log.created_holes_filled));
  add("dropped", std::to_string(log.removed_components.size()));
  add("iter", std::to_string(log.iterations.size()));
  add("result", log.success ? "clean" : "partial");
  return s;
}

StatusField level_status_field(const std::string& level_name, uint64_t vertices, uint64_t faces,
                               double max_error_percent, bool repaired) {
  std::string key = "l";
  for (char c : level_name) key += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  char err[32] = "na";  // not measured (run --no-error)
  if (max_error_percent >= 0) std::snprintf(err, sizeof err, "%.4f", max_error_percent);
  return {key, std::to_string(vertices) + "/" + std::to_string(faces) + "/" + err + (repaired ? "/r" : "")};
}

StatusString parse_status_string(const std::string& text) {
  StatusString s;
  auto fail = [&](std::size_t col, const std::string& what) {
    throw StatusParseError("status string column " + std::to_string(col + 1) + ": " + what);
  };
  std::size_t semi = text.find(';');
  s.version = text.substr(0, semi);
  if (s.version != "GFX1") fail(0, "expected the version tag GFX1, found \"" + s.version + "\"");
  std::size_t pos = semi == std::string::npos ? text.size() : semi + 1;
  if (semi == std::string::npos) fail(text.size(), "no fields");
  while (pos <= text.size()) {
    std::size_t end = text.find(';', pos);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(pos, end - pos);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) fail(pos, "expected key=value, found \"" + item + "\"");
    StatusField f{item.substr(0, eq), item.substr(eq + 1)};
    for (std::size_t k = 0; k < f.key.size(); ++k)
      if (!is_key_char(f.key[k])) fail(pos + k, "a key is lower-case letters, digits and '_'");
    if (f.value.empty()) fail(pos + eq + 1, "empty value for " + f.key);
    for (std::size_t k = 0; k < f.value.size(); ++k)
      if (!is_value_char(f.value[k])) fail(pos + eq + 1 + k, "character not allowed in a value");
    for (const auto& g : s.fields)
      if (g.key == f.key) fail(pos, "field " + f.key + " appears twice");
    s.fields.push_back(std::move(f));
    if (end == text.size()) break;
    pos = end + 1;
  }
  // The clean fields come first, in this order; later issues append their own after them.
  static const char* kOrder[] = {"v",  "f",    "shells", "loops", "nme",    "nmv",     "deg",  "dupv",
                                 "dupf", "si", "flip",   "native", "filled", "dropped", "iter", "result"};
  std::size_t n = std::min<std::size_t>(s.fields.size(), std::size(kOrder));
  for (std::size_t k = 0; k < n; ++k)
    if (s.fields[k].key != kOrder[k])
      throw StatusParseError("status string field " + std::to_string(k + 1) + ": expected " + kOrder[k] +
                             ", found " + s.fields[k].key);
  if (s.fields.size() < std::size(kOrder))
    throw StatusParseError("status string ends after " + std::to_string(s.fields.size()) + " fields; expected " +
                           std::to_string(std::size(kOrder)));
  for (const char* k : {"v", "f", "shells", "loops", "nme", "nmv", "deg", "dupv", "dupf", "si", "flip"}) {
    try {
      (void)s.before_after(k);
    } catch (const std::invalid_argument& e) {
      throw StatusParseError(std::string("status string field ") + k + ": " + e.what());
    }
  }
  const std::string& r = s.get("result");
  if (r != "clean" && r != "partial") throw StatusParseError("status field result must be clean or partial");
  return s;
}

}  // namespace gravifix
