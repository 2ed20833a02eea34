#pragma once
/// \file gravifix/errors.hpp
/// What public gravifix calls throw. Every message names the file (or the array) and what is wrong.
///  - gravifix::api::PlyError: a malformed PLY (the message has the element and line / byte offset)
///  - gravifix::api::IoError: the file system refused (missing file, unwritable output)
///  - gravifix::api::InputError: data that cannot be processed (a point cloud given to clean, a mesh
///    without a usable triangle); base of the two above
///  - gravifix::api::Cancelled: the progress callback asked to stop
///  - std::invalid_argument: a bad argument from the caller (bad option value, arrays of the wrong
///    size, an index out of range, a NaN coordinate where none is allowed)
/// Any other std::exception is a bug in gravifix.
#include <stdexcept>
#include <string>

namespace gravifix::api {

/// Base of every error caused by the data rather than by the caller.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A malformed PLY file; file() is its path.
class PlyError : public InputError {
 public:
  PlyError(const std::string& what, const std::string& file) : InputError(what), file_(file) {}
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// The file system refused (missing, unreadable or unwritable file or folder).
class IoError : public InputError {
 public:
  explicit IoError(const std::string& what) : InputError(what) {}
};

/// The progress callback returned false; a call that writes files leaves none behind.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("gravifix: cancelled by the progress callback") {}
};

}  // namespace gravifix::api
