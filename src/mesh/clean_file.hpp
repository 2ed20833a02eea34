#pragma once
// One file cleaned in core, as `gravifix clean` does it: read, refuse what has no surface, clean,
// write the mesh (face property `filled`) and its log beside it.
#include <string>

#include "mesh/clean.hpp"

namespace gravifix {

struct CleanFileResult {
  CleanLog log;          // invalid faces the reader dropped are counted as dropped invalid faces
  std::string log_text;  // what was written to OUTPUT's .log
};

/// Cleans `input` into `output` (PLY, written atomically), writes `output`'s stem + ".log" beside
/// it, and the JSON log to `log_json` when it is not empty. Throws InputError naming `input` for a
/// point cloud, faces without one usable triangle, or vertex records that were probably misread;
/// PlyError and IoError from reading and writing. The input's other vertex and face properties
/// and elements are kept (docs/attributes.md); `recompute_normals`: nx ny nz are the clean
/// mesh's own area-weighted normals.
CleanFileResult clean_file(const std::string& input, const std::string& output, const CleanOptions& options,
                           const std::string& log_json = {}, bool recompute_normals = false);

}  // namespace gravifix
