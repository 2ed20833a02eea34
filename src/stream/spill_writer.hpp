#pragma once
// Internal to the STL and OBJ converters (mesh_formats.hpp): buffered files and the binary PLY
// spill they write. Not a public header.
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/errors.hpp"

namespace gravifix::spill {

static_assert(std::endian::native == std::endian::little, "the spill is written in native order as little endian");

/// A file written or read through a 1 MiB buffer; every failure is an IoError naming the file.
class BufferedFile {
 public:
  BufferedFile(const std::string& path, bool write) : path_(path), write_(write) {
    f_ = std::fopen(path.c_str(), write ? "wb" : "rb");
    if (!f_) throw IoError(path + ": cannot " + (write ? "create" : "open") + " the file: " + std::strerror(errno));
  }
  ~BufferedFile() {
    if (f_) std::fclose(f_);
  }
  BufferedFile(const BufferedFile&) = delete;
  BufferedFile& operator=(const BufferedFile&) = delete;

  void write(const void* p, std::size_t n) {
    if (n == 0) return;  // p may be null (an empty array's data())
    if (used_ + n > kBuffer) flush();
    if (n > kBuffer) return put(p, n);
    std::memcpy(buf_.get() + used_, p, n);
    used_ += n;
  }
  template <class T>
  void write_value(const T& v) {
    write(&v, sizeof v);
  }
  /// Reads exactly n bytes; false at the end of the file (a partial record is an error).
  bool read(void* p, std::size_t n) {
    char* out = static_cast<char*>(p);
    while (n > 0) {
      if (pos_ == used_) {
        used_ = std::fread(buf_.get(), 1, kBuffer, f_);
        pos_ = 0;
        if (used_ == 0) {
          if (std::ferror(f_)) throw IoError(path_ + ": cannot read the file: " + std::strerror(errno));
          if (out != p) throw IoError(path_ + ": the file ends inside a record");
          return false;
        }
      }
      const std::size_t k = std::min(n, used_ - pos_);
      std::memcpy(out, buf_.get() + pos_, k);
      pos_ += k, out += k, n -= k;
    }
    return true;
  }
  template <class T>
  bool read_value(T& v) {
    return read(&v, sizeof v);
  }
  /// Flushes and closes; a write error (disk full) throws here, not in the destructor.
  void close() {
    if (write_) flush();
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0 && write_) throw IoError(path_ + ": cannot write the file (disk full?): " + std::strerror(errno));
  }
  const std::string& path() const { return path_; }

 private:
  void flush() {
    if (used_ > 0) put(buf_.get(), used_);
    used_ = 0;
  }
  void put(const void* p, std::size_t n) {
    if (std::fwrite(p, 1, n, f_) != n)
      throw IoError(path_ + ": cannot write the file (disk full?): " + std::strerror(errno));
  }
  static constexpr std::size_t kBuffer = std::size_t(1) << 20;
  std::string path_;
  bool write_;
  std::FILE* f_ = nullptr;
  // Not zero-filled: a small file touches only the pages it uses (a conversion has several).
  std::unique_ptr<char[]> buf_{new char[kBuffer]};
  std::size_t used_ = 0, pos_ = 0;
};

/// Removes a file however the scope ends, unless released.
struct Remover {
  std::string path;
  ~Remover() {
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

/// The vertex element of a spill: what `header` declares, in this order.
struct VertexLayout {
  uint64_t count = 0;
  bool double_precision = false;
  bool colors = false, alpha = false;  // red green blue [alpha] uchar
  bool normals = false;                // nx ny nz float
  bool texture = false;                // texture_u texture_v float
};

/// The text of a binary little-endian PLY header with a vertex and a face element
/// (`list uchar int vertex_indices`).
inline std::string header_text(const VertexLayout& v, uint64_t faces, const std::string& comment) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment " + comment + "\n";
  h += "element vertex " + std::to_string(v.count) + "\n";
  const char* t = v.double_precision ? "double" : "float";
  for (const char* c : {"x", "y", "z"}) h += std::string("property ") + t + " " + c + "\n";
  if (v.colors) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (v.alpha) h += "property uchar alpha\n";
  if (v.normals) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (v.texture) h += "property float texture_u\nproperty float texture_v\n";
  h += "element face " + std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  return h;
}

/// Writes one vertex record of `layout`.
inline void write_vertex(BufferedFile& out, const VertexLayout& layout, const double p[3], const uint8_t* rgba,
                         const float* uv, const float* normal = nullptr) {
  if (layout.double_precision) {
    out.write(p, 3 * sizeof(double));
  } else {
    const float f[3] = {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
    out.write(f, sizeof f);
  }
  if (layout.colors) out.write(rgba, layout.alpha ? 4 : 3);
  if (layout.normals) out.write(normal, 3 * sizeof(float));
  if (layout.texture) out.write(uv, 2 * sizeof(float));
}

/// Writes one face record: n (< 256) then n int32 indices (-1 for an invalid one).
inline void write_face(BufferedFile& out, const int32_t* idx, uint8_t n) {
  out.write_value(n);
  out.write(idx, std::size_t(n) * sizeof(int32_t));
}

/// Renames the finished `from` onto `to`.
inline void commit(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) throw IoError(to + ": cannot rename the finished spill into place: " + ec.message());
}

}  // namespace gravifix::spill

#include <sys/mman.h>
#include <unistd.h>

#include <charconv>
#include <cstddef>
#include <string_view>

namespace gravifix::spill {

/// A whole token as a number (a leading '+' allowed, as C's strtod allows it; "nan", "inf" too).
template <class T>
bool parse_number(std::string_view tok, T& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

/// Hands the whole pages of [begin, end) of a read-only mapping back (they stay in the page
/// cache), so that a conversion's resident set does not grow with the file it reads.
inline void release_pages(const char* begin, const char* end) {
  const uintptr_t page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  const uintptr_t lo = (reinterpret_cast<uintptr_t>(begin) + page - 1) & ~(page - 1);
  const uintptr_t hi = reinterpret_cast<uintptr_t>(end) & ~(page - 1);
  if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
}

/// Releases a mapped input's pages behind a reader, 64 MiB at a time.
class PageReleaser {
 public:
  explicit PageReleaser(const char* begin) : released_(begin) {}
  void read_up_to(const char* p) {
    if (p - released_ < kStep) return;
    release_pages(released_, p);
    released_ = p;
  }

 private:
  static constexpr std::ptrdiff_t kStep = std::ptrdiff_t(64) << 20;
  const char* released_;
};

/// The lines of a mapped text body, with their 1-based numbers; "\r\n" ends a line too. The
/// pages read are handed back as it goes (PageReleaser).
class Lines {
 public:
  Lines(const char* begin, const char* end) : p_(begin), end_(end), pages_(begin) {}
  bool next(std::string_view& line) {
    pages_.read_up_to(p_);
    if (p_ >= end_) return false;
    const char* nl = static_cast<const char*>(std::memchr(p_, '\n', std::size_t(end_ - p_)));
    const char* e = nl ? nl : end_;
    line = std::string_view(p_, std::size_t(e - p_));
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    p_ = nl ? nl + 1 : end_;
    ++number_;
    return true;
  }
  uint64_t number() const { return number_; }

 private:
  const char* p_;
  const char* end_;
  PageReleaser pages_;
  uint64_t number_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v' || c == '\r'; }

/// Splits off the next whitespace-separated token of `s` (empty at the end).
inline std::string_view next_token(std::string_view& s) {
  std::size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  std::size_t j = i;
  while (j < s.size() && !is_space(s[j])) ++j;
  const std::string_view tok = s.substr(i, j - i);
  s.remove_prefix(j);
  return tok;
}

/// A token quoted for an error message, cut at 40 characters (garbage can be long).
inline std::string quoted(std::string_view tok) {
  std::string s(tok.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "\"" + s + (tok.size() > 40 ? "...\"" : "\"");
}

inline std::string at_line(uint64_t n) { return "line " + std::to_string(n); }

}  // namespace gravifix::spill
