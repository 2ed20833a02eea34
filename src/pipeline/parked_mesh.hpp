#pragma once
// A mesh moved to a temporary file while a stage that needs the memory runs, and read back after:
// `run` parks the stitched pre-simplified mesh during the verification of the written clean mesh.
#include <string>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// Writes `mesh` (raw arrays) to `path` and empties it. Throws IoError.
void park_mesh(IndexedMesh& mesh, const std::string& path);
/// Reads back what park_mesh wrote and removes the file. Throws IoError.
IndexedMesh unpark_mesh(const std::string& path);

}  // namespace gravifix
