#include "batch/csv.hpp"

#include "core/errors.hpp"

namespace gravifix::batch {

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::string csv_line(const CsvRecord& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    line += csv_field(fields[i]);
  }
  return line + "\n";
}

std::vector<CsvRecord> parse_csv(const std::string& text, const std::string& source) {
  std::vector<CsvRecord> records;
  CsvRecord record;
  std::string field;
  std::size_t line = 1, i = 0;
  const std::size_t n = text.size();
  auto end_record = [&] {
    record.push_back(std::move(field));
    field.clear();
    records.push_back(std::move(record));
    record.clear();
  };
  while (i < n) {
    if (text[i] == '"') {  // a quoted field runs to the quote that is not doubled
      const std::size_t opened_at = line;
      for (++i;; ++i) {
        if (i >= n) throw InputError(source + ": line " + std::to_string(opened_at) + ": unterminated quoted field");
        if (text[i] == '"') {
          if (i + 1 < n && text[i + 1] == '"') {
            field += '"';
            ++i;
            continue;
          }
          ++i;
          break;
        }
        if (text[i] == '\n') ++line;
        field += text[i];
      }
      if (i < n && text[i] != ',' && text[i] != '\n' && text[i] != '\r')
        throw InputError(source + ": line " + std::to_string(line) + ": text after a closing quote");
      continue;
    }
    const char c = text[i++];
    if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
    } else if (c == '\n') {
      end_record();
      ++line;
    } else if (c != '\r' || (i < n && text[i] != '\n')) {
      field += c;
    }
  }
  if (!field.empty() || !record.empty()) end_record();  // a last line without "\n"
  return records;
}

}  // namespace gravifix::batch
