#pragma once
// CSV as RFC 4180 has it: a field holding a comma, a quote or a line break is quoted and its quotes
// doubled. The batch's tables (summary.csv, the shard summaries, every model's record) are written
// and read back with these functions only, so a failure reason with a comma or a newline in it comes
// through a record or a merge unchanged.
#include <string>
#include <vector>

namespace gravifix::batch {

using CsvRecord = std::vector<std::string>;

/// `fields` as one CSV line, "\n" included.
std::string csv_line(const CsvRecord& fields);

/// Every record of `text` (LF or CRLF line ends; a quoted field may span lines). Throws InputError
/// naming `source` and the line of an unterminated quote or of garbage after a closing quote.
std::vector<CsvRecord> parse_csv(const std::string& text, const std::string& source);

}  // namespace gravifix::batch
