#pragma once
// Charts as inline SVG text for the report pages (no script, no outside file).
#include <string>
#include <vector>

namespace gravifix::report {

/// Text with &, <, >, " escaped for HTML.
std::string html_escape(const std::string& text);

/// Horizontal bars, one per label, lengths proportional to the values; each bar labelled with its
/// value printed by `format` (e.g. "%.2f s").
std::string bar_chart_svg(const std::vector<std::string>& labels, const std::vector<double>& values, const char* format);

struct ScatterSeries {
  std::string name, colour;  // legend text, CSS colour
  std::vector<double> x, y;  // positive values (others are left out)
  std::vector<std::string> labels;  // per point, shown as its tooltip
};

/// Points on log-log axes (decades marked), several series with a legend.
std::string scatter_log_svg(const std::vector<ScatterSeries>& series, const std::string& x_title, const std::string& y_title);

/// The heat maps' colour bar: viridis from 0 to `scale` (scan units), ticks labelled in units and
/// in % of `diagonal`.
std::string colour_bar_svg(double scale, double diagonal);

}  // namespace gravifix::report
