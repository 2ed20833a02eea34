#include "svg_charts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "colour_map.hpp"

namespace gravifix::report {
namespace {

std::string fmt(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string bar_chart_svg(const std::vector<std::string>& labels, const std::vector<double>& values, const char* format) {
  const int row = 22, label_w = 190, bar_w = 420, width = label_w + bar_w + 110;
  const double top = std::max(1e-12, values.empty() ? 1.0 : *std::max_element(values.begin(), values.end()));
  std::ostringstream s;
  s << "<svg width=\"" << width << "\" height=\"" << row * labels.size() + 6
    << "\" font-family=\"sans-serif\" font-size=\"12\">";
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const double w = std::max(0.0, values[i]) / top * bar_w;
    const std::size_t y = i * row + 3;
    s << "<text x=\"" << label_w - 6 << "\" y=\"" << y + 14 << "\" text-anchor=\"end\">" << html_escape(labels[i])
      << "</text><rect x=\"" << label_w << "\" y=\"" << y + 2 << "\" width=\"" << fmt("%.1f", w)
      << "\" height=\"" << row - 6 << "\" fill=\"#3e7cb1\"/><text x=\"" << fmt("%.1f", label_w + w + 5) << "\" y=\""
      << y + 14 << "\">" << html_escape(fmt(format, values[i])) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

std::string scatter_log_svg(const std::vector<ScatterSeries>& series, const std::string& x_title, const std::string& y_title) {
  const double W = 460, H = 300, L = 70, R = 20, T = 20, B = 45;
  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
  for (const auto& se : series)
    for (std::size_t i = 0; i < se.x.size(); ++i)
      if (se.x[i] > 0 && se.y[i] > 0) {
        xlo = std::min(xlo, std::log10(se.x[i])), xhi = std::max(xhi, std::log10(se.x[i]));
        ylo = std::min(ylo, std::log10(se.y[i])), yhi = std::max(yhi, std::log10(se.y[i]));
      }
  if (!(xlo <= xhi)) xlo = 0, xhi = 1, ylo = 0, yhi = 1;
  xlo = std::floor(xlo), xhi = std::max(xlo + 1, std::ceil(xhi));
  ylo = std::floor(ylo), yhi = std::max(ylo + 1, std::ceil(yhi));
  auto px = [&](double v) { return L + (std::log10(v) - xlo) / (xhi - xlo) * (W - L - R); };
  auto py = [&](double v) { return H - B - (std::log10(v) - ylo) / (yhi - ylo) * (H - T - B); };
  std::ostringstream s;
  s << "<svg width=\"" << W << "\" height=\"" << H
    << "\" font-family=\"sans-serif\" font-size=\"11\"><rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R
    << "\" height=\"" << H - T - B << "\" fill=\"none\" stroke=\"#888\"/>";
  for (double d = xlo; d <= xhi; d += 1) {
    const double x = px(std::pow(10, d));
    s << "<line x1=\"" << x << "\" y1=\"" << T << "\" x2=\"" << x << "\" y2=\"" << H - B
      << "\" stroke=\"#ddd\"/><text x=\"" << x << "\" y=\"" << H - B + 14 << "\" text-anchor=\"middle\">1e" << int(d)
      << "</text>";
  }
  for (double d = ylo; d <= yhi; d += 1) {
    const double y = py(std::pow(10, d));
    s << "<line x1=\"" << L << "\" y1=\"" << y << "\" x2=\"" << W - R << "\" y2=\"" << y
      << "\" stroke=\"#ddd\"/><text x=\"" << L - 5 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">1e" << int(d)
      << "</text>";
  }
  s << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 8 << "\" text-anchor=\"middle\">" << html_escape(x_title)
    << "</text><text x=\"14\" y=\"" << (T + H - B) / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 14 "
    << (T + H - B) / 2 << ")\">" << html_escape(y_title) << "</text>";
  for (std::size_t k = 0; k < series.size(); ++k) {
    const auto& se = series[k];
    for (std::size_t i = 0; i < se.x.size(); ++i)
      if (se.x[i] > 0 && se.y[i] > 0)
        s << "<circle cx=\"" << fmt("%.1f", px(se.x[i])) << "\" cy=\"" << fmt("%.1f", py(se.y[i])) << "\" r=\"4\" fill=\""
          << se.colour << "\" fill-opacity=\"0.75\"><title>" << html_escape(i < se.labels.size() ? se.labels[i] : "")
          << "</title></circle>";
    s << "<circle cx=\"" << L + 12 << "\" cy=\"" << T + 12 + 16 * k << "\" r=\"4\" fill=\"" << se.colour
      << "\"/><text x=\"" << L + 20 << "\" y=\"" << T + 16 + 16 * k << "\">" << html_escape(se.name) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

std::string colour_bar_svg(double scale, double diagonal) {
  const int W = 420, bar_h = 16;
  std::ostringstream s;
  s << "<svg width=\"" << W + 80 << "\" height=\"52\" font-family=\"sans-serif\" "
       "font-size=\"11\"><defs><linearGradient id=\"viridis\">";
  for (int i = 0; i <= 16; ++i)
    s << "<stop offset=\"" << fmt("%.4f", i / 16.0) << "\" stop-color=\"" << hex(viridis(i / 16.0)) << "\"/>";
  s << "</linearGradient></defs><rect x=\"40\" y=\"4\" width=\"" << W << "\" height=\"" << bar_h
    << "\" fill=\"url(#viridis)\" stroke=\"#444\"/>";
  for (int i = 0; i <= 4; ++i) {
    const double v = scale * i / 4, x = 40 + W * i / 4.0;
    s << "<line x1=\"" << x << "\" y1=\"" << 4 + bar_h << "\" x2=\"" << x << "\" y2=\"" << 8 + bar_h
      << "\" stroke=\"#444\"/><text x=\"" << x << "\" y=\"" << 20 + bar_h << "\" text-anchor=\"middle\">"
      << fmt("%.3g", v) << "</text><text x=\"" << x << "\" y=\"" << 33 + bar_h << "\" text-anchor=\"middle\">"
      << fmt("%.4f", diagonal > 0 ? 100 * v / diagonal : 0) << " %</text>";
  }
  s << "</svg>";
  return s.str();
}

}  // namespace gravifix::report
