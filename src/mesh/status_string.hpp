#pragma once
// The one-line status string of a model: fixed syntax, documented in docs/status-string.md, and
// parsed back by parse_status_string (tests and `batch` use the parser, never ad-hoc splitting).
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "clean.hpp"

namespace gravifix {

/// A field whose value is "IN>OUT" (a count before and after), "KEPT/TOTAL", or a plain word/count.
struct StatusField {
  std::string key;
  std::string value;
};

struct StatusString {
  std::string version = "GFX1";
  std::vector<StatusField> fields;  // in the documented order

  /// The value of `key`, or throws std::out_of_range.
  const std::string& get(const std::string& key) const;
  /// For "IN>OUT" values: {IN, OUT}. Throws std::invalid_argument for other values.
  std::pair<uint64_t, uint64_t> before_after(const std::string& key) const;
  std::string str() const;
};

class StatusParseError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The status string of a clean run.
StatusString clean_status(const CleanLog& log);

/// The field of one simplification level, appended after the clean fields: key `l` + the level's
/// name in lower case (`l100k`), value `VERTICES/FACES/MAXERR` with MAXERR the symmetric
/// Hausdorff distance to the clean mesh in % of its bounding-box diagonal (4 decimals), and a
/// trailing `/r` when the level had to be repaired by the clean loop. A negative error (not
/// measured) is written `na`.
StatusField level_status_field(const std::string& level_name, uint64_t vertices, uint64_t faces,
                               double max_error_percent, bool repaired);

/// Parses a status string; throws StatusParseError naming the column of the first problem.
StatusString parse_status_string(const std::string& text);

}  // namespace gravifix
