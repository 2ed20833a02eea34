#pragma once
// Inputs the project did not make in its own order, for tests and benchmarks: copies of a mesh
// as other tools might write them. Not part of the runtime library.
#include <cstdint>

#include "core/indexed_mesh.hpp"

namespace gravifix {

/// The same mesh with its vertex order and face order permuted at random (seeded) and each
/// face's corners rotated (orientation kept); every per-vertex and per-face array moves along.
IndexedMesh shuffled_copy(const IndexedMesh& mesh, uint64_t seed);

/// `levels` midpoint subdivisions (each triangle into four) with every new vertex moved along
/// the mean of its edge's two area-weighted vertex normals by uniform noise of up to `noise`
/// times the edge length: a noisy scan at a higher resolution. New vertices are numbered after
/// the old ones, as subdivision tools write them, and take their edge's first endpoint's colour;
/// quality is dropped. The noise of a vertex depends on the seed, the level and its edge only.
IndexedMesh noisy_refinement(const IndexedMesh& mesh, int levels, double noise, uint64_t seed);

}  // namespace gravifix
