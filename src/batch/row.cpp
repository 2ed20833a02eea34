#include "batch/row.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <functional>
#include <map>
#include <sstream>

#include "batch/csv.hpp"
#include "mesh/status_string.hpp"
#include "core/errors.hpp"
#include "stream/json_text.hpp"

namespace gravifix::batch {

namespace {

enum class Group { key, status_tail, record, timing };

struct Column {
  const char* name;
  Group group;
  bool numeric;  // a JSON number when not empty
  std::function<std::string(const BatchRow&)> get;
  std::function<void(BatchRow&, const std::string&)> set;
};

Column text_column(const char* name, Group group, std::string BatchRow::*field, bool numeric = false) {
  return {name, group, numeric, [field](const BatchRow& r) { return r.*field; },
          [field](BatchRow& r, const std::string& v) { r.*field = v; }};
}

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", s);
  return b;
}

// In table order; the status-field columns go before the first of the `status_tail` group.
const std::vector<Column>& columns() {
  static const std::vector<Column> all = {
      text_column("path", Group::key, &BatchRow::path),
      text_column("outcome", Group::key, &BatchRow::outcome),
      text_column("cause", Group::key, &BatchRow::cause),
      text_column("reason", Group::key, &BatchRow::reason),
      text_column("encoding", Group::key, &BatchRow::encoding),
      text_column("vertices", Group::key, &BatchRow::vertices, true),
      text_column("faces", Group::key, &BatchRow::faces, true),
      text_column("colour", Group::key, &BatchRow::colour),
      text_column("point_cloud", Group::key, &BatchRow::point_cloud),
      text_column("shells", Group::key, &BatchRow::shells, true),
      text_column("needs_cleaning", Group::key, &BatchRow::needs_cleaning),
      text_column("status", Group::status_tail, &BatchRow::status),
      {"input_bytes", Group::status_tail, true, [](const BatchRow& r) { return std::to_string(r.input_bytes); },
       [](BatchRow& r, const std::string& v) { r.input_bytes = v.empty() ? 0 : std::stoull(v); }},
      text_column("input_hash", Group::status_tail, &BatchRow::input_hash),
      text_column("options", Group::status_tail, &BatchRow::options),
      {"run_memory_bytes", Group::status_tail, true, [](const BatchRow& r) { return std::to_string(r.run_memory); },
       [](BatchRow& r, const std::string& v) { r.run_memory = v.empty() ? 0 : std::stoull(v); }},
      text_column("welded_shells", Group::record, &BatchRow::welded_shells, true),
      {"input_mtime_ns", Group::record, true, [](const BatchRow& r) { return std::to_string(r.input_mtime_ns); },
       [](BatchRow& r, const std::string& v) { r.input_mtime_ns = v.empty() ? 0 : std::stoll(v); }},
      {"diagnose_seconds", Group::timing, true, [](const BatchRow& r) { return seconds_text(r.diagnose_seconds); },
       [](BatchRow& r, const std::string& v) { r.diagnose_seconds = v.empty() ? 0 : std::stod(v); }},
      {"run_seconds", Group::timing, true, [](const BatchRow& r) { return seconds_text(r.run_seconds); },
       [](BatchRow& r, const std::string& v) { r.run_seconds = v.empty() ? 0 : std::stod(v); }},
  };
  return all;
}

bool wanted(const Column& c, RowColumns set) {
  if (c.group == Group::timing) return set.timings;
  if (c.group == Group::record) return set.record_fields;
  return true;
}

// The parsed fields of a row's status string; none when it is empty or does not parse (a record
// from an older or broken run: the raw string is still in the `status` column).
std::vector<StatusField> status_fields(const BatchRow& r) {
  if (r.status.empty()) return {};
  try {
    return parse_status_string(r.status).fields;
  } catch (const StatusParseError&) {
    return {};
  }
}

// Every status key of the rows, in the order of first appearance (rows are sorted by path, so a
// sharded and an unsharded run get the same columns).
std::vector<std::string> status_keys(const std::vector<BatchRow>& rows) {
  std::vector<std::string> keys;
  for (const auto& r : rows)
    for (const auto& f : status_fields(r))
      if (std::find(keys.begin(), keys.end(), f.key) == keys.end()) keys.push_back(f.key);
  return keys;
}

std::string status_value(const std::vector<StatusField>& fields, const std::string& key) {
  for (const auto& f : fields)
    if (f.key == key) return f.value;
  return "";
}

bool is_level_key(const std::string& key) { return key.size() > 1 && key[0] == 'l' && std::isdigit(key[1]); }

}  // namespace

std::string rows_csv(const std::vector<BatchRow>& rows, RowColumns set) {
  const std::vector<std::string> keys = status_keys(rows);
  // One line of the table: the fixed columns, with the status fields spliced in before `status`.
  const Column* status_column = &*std::find_if(columns().begin(), columns().end(),
                                               [](const Column& c) { return c.group == Group::status_tail; });
  auto line = [&](const std::function<std::string(const Column&)>& fixed,
                  const std::function<std::string(const std::string&)>& status_field) {
    CsvRecord fields;
    for (const auto& c : columns()) {
      if (&c == status_column)
        for (const auto& k : keys) fields.push_back(status_field(k));
      if (wanted(c, set)) fields.push_back(fixed(c));
    }
    return csv_line(fields);
  };
  std::string text = line([](const Column& c) { return std::string(c.name); },
                          [](const std::string& key) { return "status_" + key; });
  for (const auto& r : rows) {
    const std::vector<StatusField> parsed = status_fields(r);
    text += line([&](const Column& c) { return c.get(r); },
                 [&](const std::string& key) { return status_value(parsed, key); });
  }
  return text;
}

std::vector<BatchRow> parse_rows_csv(const std::string& text, const std::string& source) {
  const std::vector<CsvRecord> records = parse_csv(text, source);
  if (records.empty()) throw InputError(source + ": empty table (no header line)");
  const CsvRecord& header = records[0];
  std::vector<const Column*> by_position(header.size(), nullptr);
  bool has_path = false, has_outcome = false;
  for (std::size_t i = 0; i < header.size(); ++i)
    for (const auto& c : columns())
      if (header[i] == c.name) {
        by_position[i] = &c;
        has_path |= header[i] == "path";
        has_outcome |= header[i] == "outcome";
      }
  if (!has_path || !has_outcome) throw InputError(source + ": not a gravifix batch table (no path or outcome column)");
  std::vector<BatchRow> rows;
  for (std::size_t n = 1; n < records.size(); ++n) {
    const CsvRecord& rec = records[n];
    if (rec.size() == 1 && rec[0].empty()) continue;  // a blank line
    if (rec.size() != header.size())
      throw InputError(source + ": row " + std::to_string(n) + " has " + std::to_string(rec.size()) +
                       " fields, the header " + std::to_string(header.size()));
    BatchRow row;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      if (!by_position[i]) continue;
      try {
        by_position[i]->set(row, rec[i]);
      } catch (const std::logic_error&) {  // stoull & co.
        throw InputError(source + ": row " + std::to_string(n) + ": " + header[i] + " \"" + rec[i] +
                         "\" is not a number");
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

void sort_rows(std::vector<BatchRow>& rows) {
  std::sort(rows.begin(), rows.end(), [](const BatchRow& a, const BatchRow& b) { return a.path < b.path; });
}

BatchTotals batch_totals(const std::vector<BatchRow>& rows) {
  BatchTotals t;
  for (const auto& r : rows) {
    ++t.models;
    if (r.outcome == "done") ++t.done;
    else if (r.outcome == "skipped") ++t.skipped;
    else ++t.failed;
    if (r.cause == "unreadable") ++t.unreadable;
    else if (r.point_cloud == "yes") ++t.point_clouds;
    else if (r.cause == "too_many_shells") ++t.too_many_shells;
    else if (r.cause == "no_colour") ++t.no_colour;
    else {
      ++t.usable;
      const std::vector<StatusField> fields = status_fields(r);
      // The diagnosis does not search for self-intersections; the run does (`si=N>...`).
      const std::string si = status_value(fields, "si");
      const bool needed = r.needs_cleaning == "yes" || (!si.empty() && !si.starts_with("0>"));
      t.needed_cleaning += needed;
      if (r.outcome == "failed") ++t.usable_failed;
      if (r.outcome != "done") continue;
      const std::string result = status_value(fields, "result");
      t.fixed += needed && result == "clean";
      t.partial += result == "partial";
      t.simplified += std::any_of(fields.begin(), fields.end(), [](const StatusField& f) { return is_level_key(f.key); });
    }
  }
  return t;
}

namespace {

// (label, value) in print order; the JSON key is the label with spaces as underscores.
std::vector<std::pair<std::string, uint64_t>> totals_items(const BatchTotals& t) {
  return {{"models", t.models},
          {"done", t.done},
          {"skipped", t.skipped},
          {"failed", t.failed},
          {"unreadable", t.unreadable},
          {"point clouds", t.point_clouds},
          {"too many shells", t.too_many_shells},
          {"no colour", t.no_colour},
          {"usable", t.usable},
          {"needed cleaning", t.needed_cleaning},
          {"fixed", t.fixed},
          {"partial", t.partial},
          {"usable failed", t.usable_failed},
          {"simplified", t.simplified}};
}

}  // namespace

std::string totals_text(const BatchTotals& t) {
  std::ostringstream o;
  o << "totals:\n";
  for (const auto& [label, value] : totals_items(t)) {
    char line[80];
    std::snprintf(line, sizeof line, "  %-18s %llu\n", label.c_str(), static_cast<unsigned long long>(value));
    o << line;
  }
  return o.str();
}

std::string rows_json(const std::vector<BatchRow>& rows, const std::string& options, bool timings) {
  std::ostringstream o;
  o << "{\n  \"options\": " << json_string(options) << ",\n  \"models\": [";
  const RowColumns set{timings, false};
  for (std::size_t n = 0; n < rows.size(); ++n) {
    const BatchRow& r = rows[n];
    o << (n ? ",\n    {" : "\n    {");
    bool first = true;
    for (const auto& c : columns()) {
      if (!wanted(c, set)) continue;
      const std::string v = c.get(r);
      o << (first ? "" : ", ") << json_string(c.name) << ": " << (c.numeric && !v.empty() ? v : json_string(v));
      first = false;
      if (std::string(c.name) == "status") {
        o << ", \"status_fields\": {";
        const std::vector<StatusField> fields = status_fields(r);
        for (std::size_t i = 0; i < fields.size(); ++i)
          o << (i ? ", " : "") << json_string(fields[i].key) << ": " << json_string(fields[i].value);
        o << "}";
      }
    }
    o << "}";
  }
  o << (rows.empty() ? "],\n" : "\n  ],\n") << "  \"totals\": {";
  bool first = true;
  for (auto [label, value] : totals_items(batch_totals(rows))) {
    std::replace(label.begin(), label.end(), ' ', '_');
    o << (first ? "" : ", ") << json_string(label) << ": " << value;
    first = false;
  }
  o << "}\n}\n";
  return o.str();
}

}  // namespace gravifix::batch
