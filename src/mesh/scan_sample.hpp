#pragma once
// A synthetic, scan-like terracotta fragment: a curved, slightly bumpy open shell with thin
// incisions, per-vertex terracotta colour, native holes, and (optionally) a few typical scan
// defects. Built by the project's own code so the README's commands work with no data present.
#include <cstdint>

#include "../stream/indexed_mesh.hpp"

namespace gravifix {

struct ScanSampleOptions {
  uint32_t rows = 120;        // grid resolution along the sherd's height
  uint32_t cols = 240;        // grid resolution around the vessel
  uint32_t holes = 3;         // native holes (unscanned patches) cut into the surface
  bool defects = true;        // add a few defects: duplicate face, degenerate face, fin, piercing
                              // triangle, floating island, duplicate vertices along a crack
  uint64_t seed = 1;
};

/// Deterministic for the same options. Faces are about 2 * rows * cols.
IndexedMesh make_scan_sample(const ScanSampleOptions& options = {});

}  // namespace gravifix
