#pragma once
// A canonical, spatial numbering of a mesh, so that work over it costs the same and decides the
// same whatever order the file listed its vertices and faces in. Scanner software, MeshLab,
// CloudCompare and subdivision tools each number a mesh their own way; a shuffled file is the
// worst of them. Vertices are numbered along a Morton (Z-order) curve of their positions: a range
// of consecutive ids is then a compact patch of the surface (what the simplifier's parallel
// ranges and every cache need), and the numbering is a function of the positions alone.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gravifix {

/// The vertices of `positions` (x y z per vertex, `n` vertices) in canonical order: by Morton
/// code of the position quantised to 2^21 steps over the largest extent of the used vertices'
/// bounding box, equal codes by x, then y, then z (exact doubles), equal positions by index (the
/// only place the input order shows: two vertices at one point). Vertices with used[v] == 0 (or
/// a non-finite coordinate) come last, by index; `used` may be null (every vertex is used).
/// Returns order[i] = the input index of the i-th vertex.
std::vector<uint32_t> spatial_vertex_order(const double* positions, std::size_t n, const uint8_t* used);

/// The faces (3 corners each, `nf` faces) renumbered by `rank` (input vertex -> canonical id),
/// each rotated to start at its smallest id (orientation kept), sorted by their three ids, equal
/// faces by index; an index out of range (>= rank.size()) ranks after every vertex and keeps its
/// value. Writes the renumbered corners to `out` (3 * nf) and returns order[i] = the input index
/// of the i-th face.
std::vector<uint32_t> canonical_face_order(const uint32_t* triangles, std::size_t nf,
                                           const std::vector<uint32_t>& rank, std::vector<uint32_t>& out);

struct IndexedMesh;

/// A mesh renumbered canonically: `mesh` with its vertices in spatial_vertex_order (used: the
/// vertices an in-range face names) and its faces in canonical_face_order, every per-vertex and
/// per-face array moved along.
struct CanonicalMesh {
  std::vector<uint32_t> vertex_order;  // canonical vertex -> input vertex
  std::vector<uint32_t> face_order;    // canonical face -> input face
  std::vector<uint8_t> face_rotation;  // canonical corner k = input corner (k + rotation) % 3
};
CanonicalMesh canonical_order(const IndexedMesh& mesh, IndexedMesh& out);

/// Whether a mesh's numbering already walks its surface locally, judged on up to 4096 faces
/// spread over the list: consecutive faces mostly share a vertex and a face's vertex ids lie close
/// together (a scan's rows, a canonical order). A shuffled file fails both. Passes that do not
/// depend on the numbering for their result use it to decide whether renumbering pays.
bool numbering_is_local(const IndexedMesh& mesh);

}  // namespace gravifix
