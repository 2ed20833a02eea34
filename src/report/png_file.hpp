#pragma once
// PNG files through libpng, with fixed compression settings so equal pictures give equal bytes.
#include <string>

#include "image.hpp"

namespace gravifix::report {

/// Writes `image` to "<path>.tmp.<pid>" and renames it onto `path` when complete (no half-written
/// picture is ever left under its name). Throws IoError naming the file.
void write_png(const std::string& path, const Image& image);

/// Reads an 8-bit RGB PNG written by write_png (tests). Throws IoError naming the file.
Image read_png(const std::string& path);

}  // namespace gravifix::report
