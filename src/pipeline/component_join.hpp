#pragma once
// Joining close components in a split scan: the partition's counterpart of clean's
// join_close_components (src/mesh/clean_stages.cpp), with the same rule. A component joins the
// largest where at least two of its boundary edges land on boundary edges of the largest (both
// ends within the tolerance of the two ends of one edge); the ends of those edges are snapped
// onto their partners. The partition applies the snaps as welds, so every cluster sees the joined
// mesh as its input.

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace gravifix {

struct ComponentJoin {
  std::vector<std::pair<uint32_t, uint32_t>> snaps;  // (vertex, the largest's vertex it lands on), by vertex
  std::vector<uint32_t> joined;                      // roots of the joined components, increasing
};

/// Calls its argument once per kept face with the face's 3 (welded) vertex ids and its component root.
using ComponentFaces = std::function<void(const std::function<void(const uint32_t* v, uint32_t root)>&)>;

/// `faces` is walked twice. Only faces of `largest` and of `candidates` (roots, largest first) are
/// looked at; `position` gives a vertex's coordinates. Of the candidates, the largest are kept
/// while their boundary vertices add up to at most `max_boundary_vertices` (a scan with a million
/// specks of noise must not cost a million cells per speck); `skipped` counts the others. Memory:
/// about 60 bytes per candidate face, a 2 MiB bitmap, and the largest's faces near the candidates'
/// boundaries.
ComponentJoin join_close_components(const ComponentFaces& faces, const std::function<void(uint32_t, double*)>& position,
                                    uint32_t largest, const std::vector<uint32_t>& candidates, double tol,
                                    std::size_t max_boundary_vertices, uint64_t& skipped);

}  // namespace gravifix
