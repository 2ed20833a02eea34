#pragma once
// The streamed sherd: large scan-like inputs for the scale benchmarks (bench/gen_scan), a
// terracotta sherd of about N triangles written straight to a binary little-endian PLY, ring by
// ring, with no mesh in memory: about 10 MB whatever N (measured from 4M to 60M triangles), and
// two cores compute the vertices (about 10M triangles/s).
//
// The shape (mm): a piece of a thick-walled wheel-thrown pot, about 120 wide (along the arc), 115
// high, 7 thick, with the pot's rim along its top and three broken edges. One closed shell
// of genus 0 before the native holes are cut:
//   * a tube of V + 1 rings across the arc; each ring runs up the outer face (C quads), over the
//     rim (an arch 2.2 mm high, T quads), down the inner face (C) and across the broken bottom
//     edge (T): L = 2C + 2T vertices a ring, 2 V L faces;
//   * each broken side edge closes one end of the tube: a C x T grid (the Coons patch of its ring)
//     with (C - 1)(T - 1) interior vertices and 2 C T faces.
//   Closed: faces F = 2 V L + 4 C T, vertices = (V + 1) L + 2 (C - 1)(T - 1) = F / 2 + 2.
// Three native holes (two in the outer face, one in the inner) drop the quads whose centres lie in
// a disk (an ellipse of the grid); vertices that no kept face uses are not written. A disk's row
// runs are nested around one centre, so consecutive runs overlap and each hole has one simple
// boundary loop (no pinched vertex). Bumps, throwing ridges inside, four incisions (grooves about
// 0.7 mm wide and 0.25 mm deep) in the outer face, smoothly varying terracotta colour with firing
// clouds, a grey core on the breaks; positions are rounded to float (the file stores floats).
//
// With defects: at the sites of a lattice over both faces (about 1,450 at 4M faces and above, fewer
// on coarse grids; shuffled by the seed, clear of the holes and of each other), in equal shares:
//   duplicate vertex  a bit-identical copy of a vertex, used by that vertex's faces in one quad:
//                     the fan opens into a zero-width slit (one 4-edge boundary loop, and faces
//                     that touch across it are reported as intersecting pairs);
//   zero-area face    an edge split at its exact midpoint, the T-junction closed by the face
//                     (a, b, midpoint); a and b are snapped to 2^-14 mm so it is exact in float;
//   repeated index    an extra face (a, a, b);
//   duplicate face    a face written twice (same indices, same order);
//   spike             a vertex pushed 9.5 mm along the wall's normal, through the other face: its
//                     fan crosses that face (self-intersections, nothing else changes);
// and 6 flipped faces. The counts are printed.
//
// Counts are exact in the header (computed from the plan before anything is written, checked at
// the end); the file is written to OUT.tmp and renamed when complete. Byte counts are 64-bit (60M
// triangles are 1.25 GB: 16-byte vertices, 13-byte faces); indices are int32, as the header says.
// Deterministic: the same options give the same file.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gravifix::sample {

constexpr uint64_t kStreamedSherdMinFaces = 20'000;
constexpr uint64_t kStreamedSherdMaxFaces = 2'000'000'000;

struct StreamedSherdOptions {
  uint64_t faces = 4'000'000;  // about; from kStreamedSherdMinFaces to kStreamedSherdMaxFaces
  uint64_t seed = 1;
  bool defects = false;
};

/// What was written, for the caller to report.
struct StreamedSherdSummary {
  uint64_t vertices = 0, faces = 0, bytes = 0;
  uint32_t rings = 0, ring_vertices = 0;  // V + 1 rings of L vertices
  uint32_t face_quads = 0, wall_quads = 0;  // C quads up each face, T over the rim and the break
  double cell_across = 0, cell_up = 0;    // cell size (mm) across the arc and up the faces
  std::size_t holes = 0;
  uint64_t cut_quads = 0, removed_vertices = 0;
  std::vector<std::pair<std::string, uint32_t>> defects;  // per kind: what, how many (empty without)
};

/// Writes the sherd to `path` (through `path`.tmp, renamed when complete, removed on failure).
/// Throws std::invalid_argument when options.faces is out of range, IoError when writing fails.
StreamedSherdSummary write_streamed_sherd(const std::string& path, const StreamedSherdOptions& options);

}  // namespace gravifix::sample
