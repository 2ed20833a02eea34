#include "values.hpp"

#include <algorithm>
#include <optional>
#include <stdexcept>

namespace gravifix::cli {

namespace {

// Digits only, at most 19 of them (so any fits in 64 bits); nullopt for anything else.
std::optional<uint64_t> digits_value(const std::string& text) {
  const bool digits = !text.empty() && text.size() <= 19 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits) return std::nullopt;
  return std::stoull(text);
}

}  // namespace

uint64_t parse_byte_size(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  uint64_t unit = 1;
  const std::string suffix = text.substr(used);
  if (suffix == "K" || suffix == "k")
    unit = uint64_t(1) << 10;
  else if (suffix == "M" || suffix == "m")
    unit = uint64_t(1) << 20;
  else if (suffix == "G" || suffix == "g")
    unit = uint64_t(1) << 30;
  else if (!suffix.empty())
    used = 0;
  if (used == 0 || v <= 0)
    throw std::invalid_argument(option + ": \"" + text + "\" is not a size (e.g. 4G, 512M)");
  return static_cast<uint64_t>(v * double(unit));
}

uint64_t parse_count(const std::string& text, const std::string& option, uint64_t min, uint64_t max) {
  const std::optional<uint64_t> v = digits_value(text);
  if (!v || *v < min || *v > max)
    throw std::invalid_argument(option + ": \"" + text + "\" is not a whole number from " +
                                std::to_string(min) +
                                (max == UINT64_MAX ? std::string(" up") : " to " + std::to_string(max)));
  return *v;
}

double parse_seconds(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double s = -1;
  try {
    s = std::stod(text, &used);
  } catch (const std::logic_error&) {
  }
  if (used != text.size() || !(s > 0))
    throw std::invalid_argument(option + " \"" + text + "\" is not a number of seconds");
  return s;
}

std::vector<uint64_t> parse_level_targets(const std::string& text, const std::string& option) {
  auto bad = [&](const std::string& item) {
    return std::invalid_argument(option + ": bad target \"" + item +
                                 "\" (whole numbers above 0, comma-separated)");
  };
  if (text.empty()) throw std::invalid_argument(option + " is empty");
  std::vector<uint64_t> targets;
  for (std::size_t start = 0;;) {  // split by hand: getline would drop a trailing empty item
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::optional<uint64_t> v = digits_value(item);
    if (!v || *v == 0) throw bad(item);
    targets.push_back(*v);
    if (comma == std::string::npos) return targets;
    start = comma + 1;
  }
}

void parse_report_size(const std::string& text, const std::string& option, int& width, int& height) {
  const auto x = text.find('x');
  if (x == std::string::npos)
    throw std::invalid_argument(option + ": \"" + text + "\" is not WIDTHxHEIGHT (e.g. 1024x768)");
  width = int(parse_count(text.substr(0, x), option + " (width)", 16, 8192));
  height = int(parse_count(text.substr(x + 1), option + " (height)", 16, 8192));
}

std::pair<unsigned, unsigned> parse_shard(const std::string& text, const std::string& option) {
  const std::size_t slash = text.find('/');
  if (slash != std::string::npos) {
    const std::optional<uint64_t> i = digits_value(text.substr(0, slash)),
                                  n = digits_value(text.substr(slash + 1));
    if (i && n && *n >= 1 && *i < *n && *n <= UINT32_MAX) return {unsigned(*i), unsigned(*n)};
  }
  throw std::invalid_argument(option + " \"" + text + "\" must be I/N with 0 <= I < N (e.g. 0/4)");
}

}  // namespace gravifix::cli
