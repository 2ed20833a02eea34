#pragma once
// The gravifix subcommands. Each takes its arguments (after the subcommand name) and returns the
// process exit code; library errors are caught in main.
#include <cstdint>
#include <string>
#include <vector>

namespace gravifix::report {
struct RunReport;
}

namespace gravifix::cli {

/// Exit codes, documented in docs/cli.md.
enum ExitCode : int {
  kOk = 0,
  kUsage = 1,         // bad command line
  kInputError = 2,    // at least one input could not be read (others are still reported)
  kInternal = 3,      // unexpected failure (a bug)
  kNotClean = 4,      // clean wrote its best result, but some check still fails (see the log)
  kIncomplete = 5,    // merge: a shard is missing or did not finish; nothing written
};

int diagnose_command(const std::vector<std::string>& args);
int sample_command(const std::vector<std::string>& args);
int clean_command(const std::vector<std::string>& args);
int compare_command(const std::vector<std::string>& args);
int simplify_command(const std::vector<std::string>& args);
int run_command(const std::vector<std::string>& args);
int batch_command(const std::vector<std::string>& args);
int merge_command(const std::vector<std::string>& args);
int report_command(const std::vector<std::string>& args);

/// "4G", "512M", "100K", "123" -> bytes; throws std::invalid_argument naming `option`.
uint64_t parse_byte_size(const std::string& text, const std::string& option);
/// A whole number of digits only (no sign: std::stoul would wrap "-1") in [min, max]; throws
/// std::invalid_argument naming `option` otherwise.
uint64_t parse_count(const std::string& text, const std::string& option, uint64_t min = 0,
                     uint64_t max = UINT64_MAX);

/// "1024x768" -> width, height (16 to 8192 each); throws std::invalid_argument naming `option`.
void parse_report_size(const std::string& text, const std::string& option, int& width, int& height);
/// "wrote DIR/SCAN_report.html (...)" and the report's notes, on stdout.
void print_report(const report::RunReport& report);

}  // namespace gravifix::cli
