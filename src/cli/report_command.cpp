// `gravifix report DIR/SCAN.log.jsonl`: the visual report of a finished run (src/report).
#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "commands.hpp"
#include "report/run_report.hpp"

namespace gravifix::cli {

void print_report(const report::RunReport& r) {
  std::cout << "wrote " << r.html_path << " (" << r.pictures.size() << " pictures in report/, " << r.seconds << " s:";
  for (const auto& step : r.timings)
    std::cout << " " << step.name << " " << step.seconds << " s (peak " << (step.peak_rss_bytes >> 20) << " MiB)";
  std::cout << ")\n";
  for (const std::string& n : r.notes) std::cout << "  note: " << n << "\n";
}

int report_command(const std::vector<std::string>& args) {
  report::RunReportOptions opt;
  const std::string log = Args("report")
                              .text("--input", opt.input)
                              .picture_size("--report-size", opt.width, opt.height)
                              .parse_one(args, "report: one run log at a time");
  if (log.empty()) throw std::invalid_argument("report: give the run's log, DIR/SCAN.log.jsonl");
  print_report(report::write_run_report(log, opt));
  return kOk;
}

}  // namespace gravifix::cli
