#pragma once
// What the pictures mark on a mesh: its defective faces and its boundary rims.
#include <cstdint>
#include <utility>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix::report {

/// Face classes, in the palette order of the input pictures.
enum DefectClass : uint8_t { kNoDefect = 0, kNonManifold = 1, kIntersecting = 2, kDegenerate = 3 };

struct DefectFaces {
  std::vector<uint8_t> face_class;  // per face; a face in several classes gets the highest
  uint64_t nonmanifold = 0, intersecting = 0, degenerate = 0;  // faces per class (before the override)
};

/// Non-manifold faces (at an edge with more than two faces), self-intersecting faces
/// (find_self_intersections: exact) and degenerate faces (a repeated index or exactly collinear
/// corners). Faces with an index out of range are left out.
DefectFaces find_defect_faces(const IndexedMesh& mesh);

/// The edges of the faces of class `cls` (to draw them: a degenerate face has no area to hit).
std::vector<std::pair<uint32_t, uint32_t>> class_edges(const IndexedMesh& mesh, const std::vector<uint8_t>& face_class,
                                                       uint8_t cls);

/// Edges with exactly one face: the rims of the holes (after clean, only native ones).
std::vector<std::pair<uint32_t, uint32_t>> boundary_edges(const IndexedMesh& mesh);

}  // namespace gravifix::report
