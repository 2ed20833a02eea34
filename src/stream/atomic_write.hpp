#pragma once
#include <string>

namespace gravifix {

/// Writes `text` to "<path>.tmp.<pid>" and renames it onto `path` when complete. Throws IoError.
void write_text_atomic(const std::string& path, const std::string& text);

}  // namespace gravifix
