#pragma once
// The values options take: sizes, whole numbers, seconds, level targets, picture sizes, shards.
// Each throws std::invalid_argument naming `option` (the command and the option as typed,
// "run: --threads") and the text, so a bad value is a usage error (exit 1) wherever it is given.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gravifix::cli {

/// "4G", "512M", "100K", "123" -> bytes.
uint64_t parse_byte_size(const std::string& text, const std::string& option);
/// A whole number of digits only (no sign: std::stoul would wrap "-1") in [min, max].
uint64_t parse_count(const std::string& text, const std::string& option, uint64_t min = 0,
                     uint64_t max = UINT64_MAX);
/// A number of seconds above 0 ("90", "1.5").
double parse_seconds(const std::string& text, const std::string& option);
/// "1000000,100000,50000" -> the level targets, each a whole number above 0, in the order given.
std::vector<uint64_t> parse_level_targets(const std::string& text, const std::string& option);
/// "1024x768" -> width, height (16 to 8192 each).
void parse_report_size(const std::string& text, const std::string& option, int& width, int& height);
/// "3/8" -> {3, 8}, with 0 <= I < N.
std::pair<unsigned, unsigned> parse_shard(const std::string& text, const std::string& option);

}  // namespace gravifix::cli
