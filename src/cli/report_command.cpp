// `gravifix report DIR/SCAN.log.jsonl`: the visual report of a finished run (src/report).
#include <iostream>
#include <stdexcept>

#include "commands.hpp"
#include "report/run_report.hpp"

namespace gravifix::cli {

void parse_report_size(const std::string& text, const std::string& option, int& width, int& height) {
  const auto x = text.find('x');
  if (x == std::string::npos) throw std::invalid_argument(option + ": \"" + text + "\" is not WIDTHxHEIGHT (e.g. 1024x768)");
  width = int(parse_count(text.substr(0, x), option + " (width)", 16, 8192));
  height = int(parse_count(text.substr(x + 1), option + " (height)", 16, 8192));
}

void print_report(const report::RunReport& r) {
  std::cout << "wrote " << r.html_path << " (" << r.pictures.size() << " pictures in report/, " << r.seconds << " s:";
  for (const auto& step : r.timings)
    std::cout << " " << step.name << " " << step.seconds << " s (peak " << (step.peak_rss_bytes >> 20) << " MiB)";
  std::cout << ")\n";
  for (const std::string& n : r.notes) std::cout << "  note: " << n << "\n";
}

int report_command(const std::vector<std::string>& args) {
  std::string log;
  report::RunReportOptions opt;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw std::invalid_argument("report: " + a + " needs a value");
      return args[++i];
    };
    if (a == "--input") opt.input = value();
    else if (a == "--report-size") parse_report_size(value(), "report: --report-size", opt.width, opt.height);
    else if (a.starts_with("-")) throw std::invalid_argument("report: unknown option " + a);
    else if (log.empty()) log = a;
    else throw std::invalid_argument("report: one run log at a time");
  }
  if (log.empty()) throw std::invalid_argument("report: give the run's log, DIR/SCAN.log.jsonl");
  print_report(report::write_run_report(log, opt));
  return kOk;
}

}  // namespace gravifix::cli
