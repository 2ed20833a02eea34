#pragma once
// The CGAL peer of bench_simplify: Lindstrom & Turk's memoryless simplification ("Fast and
// memory efficient polygonal simplification", 1998) as CGAL's Surface_mesh_simplification runs
// it, full edge collapses to the LT optimal position (new positions, unlike gravifix's and
// meshoptimizer's half-edge collapses), stopped at `target` vertices.
// Kept in its own translation unit: CGAL's headers take most of bench_simplify's compile time.
#include <cstdint>

#include "core/indexed_mesh.hpp"

gravifix::IndexedMesh cgal_lindstrom_turk(const gravifix::IndexedMesh& in, uint64_t target);
