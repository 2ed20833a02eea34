#pragma once
// The gravifix subcommands. Each takes its arguments (after the subcommand name) and returns the
// process exit code; library errors are caught in main.
#include <string>
#include <vector>

#include "batch/exit_code.hpp"

namespace gravifix::report {
struct RunReport;
}

namespace gravifix::cli {

int diagnose_command(const std::vector<std::string>& args);
int sample_command(const std::vector<std::string>& args);
int clean_command(const std::vector<std::string>& args);
int compare_command(const std::vector<std::string>& args);
int simplify_command(const std::vector<std::string>& args);
int run_command(const std::vector<std::string>& args);
int batch_command(const std::vector<std::string>& args);
int merge_command(const std::vector<std::string>& args);
int report_command(const std::vector<std::string>& args);

/// "wrote DIR/SCAN_report.html (...)" and the report's notes, on stdout.
void print_report(const report::RunReport& report);

}  // namespace gravifix::cli
