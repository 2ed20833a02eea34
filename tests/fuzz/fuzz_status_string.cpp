// The status-string parser on arbitrary text: a StatusParseError, or a string that prints back
// to itself and parses again to the same fields.
#include <cstddef>
#include <cstdint>
#include <string>

#include "mesh/status_string.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const gravifix::StatusString s = gravifix::parse_status_string(text);
    const std::string again = s.str();
    const gravifix::StatusString t = gravifix::parse_status_string(again);
    if (t.str() != again) __builtin_trap();
  } catch (const gravifix::StatusParseError&) {
  }
  return 0;
}
