#pragma once
// A synthetic, scan-like terracotta fragment: a curved, slightly bumpy thick sherd (outer face,
// inner face and the broken edge joining them) with thin incisions, per-vertex terracotta colour,
// native holes, and (optionally) a few typical scan defects. Built by the project's own code so the
// README's commands work with no data present.
//
// The sherd is about 120 x 115 mm with a 7 mm wall whatever the resolution; rows and cols only set
// the sampling density. Every horizontal ring of the closed shell runs along the outer face, across
// one broken edge, back along the inner face and across the other broken edge:
//   L = 2 * floor(cols / 2) vertices per ring, T = max(1, round(floor(cols / 2) * 7 / 127)) quads
//   across the wall, C = floor(cols / 2) - T quads across each face.
// Without holes and defects the mesh is closed, consistently oriented (outward normals), genus 0:
//   faces = 2 * rows * L + 4 * T * C  (rings plus the top and bottom broken edges; about
//   1.055 * 2 * rows * cols), vertices = faces / 2 + 2.
// rows and cols are first raised to 16 and 32, and to about 9 cells per slot of the layout below
// (3 holes: rows >= 28, cols >= 78); the formulas use the raised values.
// Each hole removes the faces around one disk of the outer face (one simple boundary loop). Defects
// add exactly 14 faces: one reversed duplicate, a zero-area face (split edge, exactly collinear) and a
// repeated-index face, a fin, a piercing triangle, an 8-triangle floating island; plus a crack of
// duplicated vertices (zero-width boundary loop, and faces touching along it). Holes and defects
// each sit in their own slot of a coarse grid over the outer face and never share a vertex; a hole
// that would come within a cell of another or of a defect shrinks (down to the fan of one vertex
// on very coarse grids). Holes do not depend on `defects`. Coordinates are rounded to float, so
// writing the mesh with float coordinates loses nothing.
#include <cstdint>

#include "core/indexed_mesh.hpp"

namespace gravifix {

struct ScanSampleOptions {
  uint32_t rows = 120;  // grid resolution along the sherd's height
  uint32_t cols = 240;  // grid resolution around one horizontal ring of the shell
  uint32_t holes = 3;   // native holes (unscanned patches) cut into the surface
  bool defects = true;  // add a few defects: duplicate face, degenerate face, fin, piercing
                        // triangle, floating island, duplicate vertices along a crack
  uint64_t seed = 1;
};

/// Deterministic for the same options. Faces are about 2 * rows * cols (formula above).
IndexedMesh make_scan_sample(const ScanSampleOptions& options = {});

/// Faces of the closed shell on these options' grid, before holes are cut and defects added:
/// 2 * rows * L + 4 * T * C (see above).
uint64_t scan_sample_closed_face_count(const ScanSampleOptions& options);

/// Rows and cols (about 1:2, so cells are nearly square) whose sample has close to target_faces
/// faces; the other fields keep their defaults (holes remove well under 1% of the faces). Targets
/// below the smallest grid (about 4,600 faces) give the smallest grid.
ScanSampleOptions scan_sample_options_for_faces(uint64_t target_faces);

/// A closed plate of thickness t over [-1, 1]^2 (n x n vertices per side), both sides bent by the
/// same bumps plus their own small deterministic noise (amplitude 0.15 t), joined by a one-strip
/// rim: the shape of a thin sherd, whose two sides an unguarded simplification pushes through
/// each other (tests and bench/thin_plates). Deterministic for a seed; no colours.
IndexedMesh make_thin_plate(uint32_t n, double t, uint32_t seed);

}  // namespace gravifix
