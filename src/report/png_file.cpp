#include "png_file.hpp"

#include <png.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "core/errors.hpp"

namespace gravifix::report {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors through longjmp by default; this turns them into a message the caller throws.
void on_png_error(png_structp png, png_const_charp message) {
  *static_cast<std::string*>(png_get_error_ptr(png)) = message;
  png_longjmp(png, 1);
}
void on_png_warning(png_structp, png_const_charp) {}

// Returns an empty string on success, else libpng's message. Kept free of C++ objects with
// destructors between setjmp and the longjmp that may come back to it.
std::string encode(std::FILE* f, const Image& image, const std::vector<png_bytep>& rows) {
  std::string error;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, on_png_error, on_png_warning);
  if (!png) return "libpng could not start";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return "libpng could not start";
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return error.empty() ? std::string("libpng failed") : error;
  }
  png_init_io(png, f);
  // Fixed settings: the same picture always compresses to the same bytes. Level 3, not zlib's
  // default 6: a 1024x768 render compresses 3.5 times faster for 8 % more bytes (measured,
  // docs/benchmarks.md), and zlib is serial per picture.
  png_set_compression_level(png, 3);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_ALL_FILTERS);
  png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_write_info(png, info);
  png_write_image(png, const_cast<png_bytepp>(rows.data()));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return {};
}

}  // namespace

void write_png(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0) throw IoError(path + ": cannot write an empty picture");
  const std::string temp = path + ".tmp." + std::to_string(::getpid());
  std::vector<png_bytep> rows(std::size_t(image.height));
  for (int y = 0; y < image.height; ++y)
    rows[std::size_t(y)] = const_cast<png_bytep>(&image.rgb[std::size_t(y) * std::size_t(image.width) * 3]);
  std::string error;
  {
    File f(std::fopen(temp.c_str(), "wb"));
    if (!f) throw IoError(path + ": cannot open for writing");
    error = encode(f.get(), image, rows);
    if (error.empty() && (std::fflush(f.get()) != 0 || std::ferror(f.get()))) error = "write failed (disk full?)";
  }
  std::error_code ec;
  if (error.empty()) std::filesystem::rename(temp, path, ec);
  if (!error.empty() || ec) {
    std::filesystem::remove(temp, ec);
    throw IoError(path + ": " + (error.empty() ? "cannot rename the finished picture into place" : error));
  }
}

Image read_png(const std::string& path) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) throw IoError(path + ": " + img.message);
  img.format = PNG_FORMAT_RGB;
  Image out;
  out.width = int(img.width);
  out.height = int(img.height);
  out.rgb.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, out.rgb.data(), 0, nullptr)) {
    png_image_free(&img);
    throw IoError(path + ": " + img.message);
  }
  return out;
}

}  // namespace gravifix::report
