#pragma once
// Minimal JSON text helpers for logs and reports (the project writes JSON, it never parses it).
#include <cstdio>
#include <string>

namespace gravifix {

/// `s` as a JSON string literal, quotes included.
inline std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\r': o += "\\r"; break;
      case '\t': o += "\\t"; break;
      default:
        if (c < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += static_cast<char>(c);
        }
    }
  }
  return o + "\"";
}

/// A finite double as JSON (JSON has no NaN/Inf: those become null).
inline std::string json_number(double x) {
  if (x != x || x - x != 0) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", x);
  return b;
}

}  // namespace gravifix
