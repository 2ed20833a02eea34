#pragma once
#include <string>

namespace gravifix {

/// Writes `text` to "<path>.tmp.<pid>" and renames it onto `path` when complete. Throws IoError.
void write_text_atomic(const std::string& path, const std::string& text);

/// Makes the output folder `dir` (and its parents) when it is not there, as `batch` does; nothing
/// for an empty `dir` (the input's folder). Throws IoError naming the folder when it cannot.
void make_output_folder(const std::string& dir);

/// From now on every output (PLY or text) refuses to start or to be renamed into place (IoError):
/// an interrupted `run` removes the temporary outputs it sees, and none may appear after that.
void refuse_new_outputs() noexcept;

}  // namespace gravifix
