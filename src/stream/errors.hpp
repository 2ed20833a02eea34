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

}  // namespace gravifix
