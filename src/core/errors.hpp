#pragma once
// Typed errors for bad input. Every message names the file, what was being read, where (line for
// ascii, byte offset for binary) and what was expected, so a user can find the problem.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace gravifix {

/// Base of every error caused by the data (not by the caller): main maps it to an exit code.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A PLY file that is malformed: not a PLY, bad header, truncated body, garbage tokens, bad indices.
class PlyError : public InputError {
 public:
  PlyError(const std::string& file, const std::string& where, const std::string& what)
      : InputError(file + ": " + where + ": " + what), file_(file) {}
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// The file system refused: missing file, unreadable, cannot write output.
class IoError : public InputError {
 public:
  explicit IoError(const std::string& what) : InputError(what) {}
};

/// The input shrank, was rewritten or could not be read (EIO) while it was being read: the data
/// read may be a mix of two versions, so nothing made from it is kept.
class InputChangedError : public IoError {
 public:
  InputChangedError(const std::string& file, const std::string& detail)
      : IoError(file + ": the input changed while it was being read (" + detail + "); nothing was written from it"),
        file_(file) {}
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// A mesh whose faces overlap in more pairs than the intersection search's cap
/// (intersection_candidate_cap): most faces cross most others, a triangle soup rather than a
/// scanned surface, and deciding every pair would be quadratic in the faces. `clean` refuses it.
/// The message names no file (the library is given a mesh); the command adds the file's name.
/// `whose` says whose faces they are ("its": the file's; a run's cluster says so).
class FaceSoupError : public InputError {
 public:
  FaceSoupError(uint64_t faces, uint64_t cap, const std::string& whose = "its")
      : InputError("more than " + std::to_string(cap) + " pairs of " + whose + " " + std::to_string(faces) +
                   " faces overlap: a triangle soup, not a scanned surface; not cleaned (deciding "
                   "every pair would take time quadratic in the faces)") {}
};

/// A mesh with face records but no usable triangle, which `clean` and `run` refuse as they refuse a
/// point cloud: every record has fewer than 3 corners or a bad index (the reader drops those), or
/// every triangle left has a corner at a NaN/Inf vertex (no part of the surface).
inline InputError no_usable_triangle_error(const std::string& path, uint64_t records, uint64_t too_short,
                                           uint64_t invalid, uint64_t at_nonfinite) {
  std::string why;
  auto part = [&](uint64_t n, const char* what) {
    if (n) why += (why.empty() ? "" : ", ") + std::to_string(n) + what;
  };
  part(too_short, " with fewer than 3 corners");
  part(invalid, " with a negative or out-of-range vertex index");
  part(at_nonfinite, " triangles with a corner at a NaN/Inf vertex");
  return InputError(path + ": no usable triangle in its " + std::to_string(records) + " face records (" + why +
                    "): there is no surface to clean");
}

}  // namespace gravifix
