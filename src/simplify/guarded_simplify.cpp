#include "guarded_simplify.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <unordered_map>

#include "mesh/self_intersections.hpp"
#include "seam_locks.hpp"

namespace gravifix {

namespace {

// Flags the input faces whose centroid lies in a box around a crossing: the two faces' box, grown
// by its own largest extent on every side (the faces around the crossing move with it). Boxes
// are found through a grid of cells three times the median growth, each box in the cells it
// spans; a box spanning thousands of cells (a crossing of a far coarser level) is looked at for
// every face instead.
uint64_t watch_around(const IndexedMesh& mesh, const SimplifyLevel& level,
                      const std::vector<std::pair<uint32_t, uint32_t>>& pairs, std::vector<uint8_t>& watch) {
  struct Box {
    double lo[3], hi[3];
  };
  std::vector<Box> boxes;
  std::vector<double> grows;
  const std::vector<double>& P = level.mesh.positions;
  const std::vector<uint32_t>& T = level.mesh.triangles;
  for (const auto& [a, b] : pairs) {
    Box x;
    for (int k = 0; k < 3; ++k) {
      x.lo[k] = INFINITY;
      x.hi[k] = -INFINITY;
    }
    for (const uint32_t f : {a, b})
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          const double c = P[3 * std::size_t(T[3 * std::size_t(f) + i]) + k];
          x.lo[k] = std::min(x.lo[k], c);
          x.hi[k] = std::max(x.hi[k], c);
        }
    const double grow = std::max({x.hi[0] - x.lo[0], x.hi[1] - x.lo[1], x.hi[2] - x.lo[2]});
    for (int k = 0; k < 3; ++k) {
      x.lo[k] -= grow;
      x.hi[k] += grow;
    }
    grows.push_back(grow);
    boxes.push_back(x);
  }
  if (boxes.empty()) return 0;
  std::nth_element(grows.begin(), grows.begin() + grows.size() / 2, grows.end());
  const double cell = 3 * grows[grows.size() / 2];
  if (!(cell > 0)) return 0;
  auto at = [&](double c) { return static_cast<int64_t>(std::floor(c / cell)); };
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (uint64_t(x) & 0x1fffff) << 42 | (uint64_t(y) & 0x1fffff) << 21 | (uint64_t(z) & 0x1fffff);
  };
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  std::vector<uint32_t> big;
  for (uint32_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    double cells = 1;
    for (int k = 0; k < 3; ++k) cells *= double(at(b.hi[k]) - at(b.lo[k]) + 1);
    if (cells > 4096) {
      big.push_back(i);
      continue;
    }
    for (int64_t x = at(b.lo[0]); x <= at(b.hi[0]); ++x)
      for (int64_t y = at(b.lo[1]); y <= at(b.hi[1]); ++y)
        for (int64_t z = at(b.lo[2]); z <= at(b.hi[2]); ++z) grid[key(x, y, z)].push_back(i);
  }
  auto holds = [&](uint32_t i, const double* c) {
    const Box& x = boxes[i];
    return c[0] >= x.lo[0] && c[0] <= x.hi[0] && c[1] >= x.lo[1] && c[1] <= x.hi[1] && c[2] >= x.lo[2] && c[2] <= x.hi[2];
  };
  uint64_t added = 0;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    if (watch[f]) continue;
    double c[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) c[k] += mesh.positions[3 * std::size_t(mesh.triangles[3 * f + i]) + k] / 3;
    bool in = std::any_of(big.begin(), big.end(), [&](uint32_t i) { return holds(i, c); });
    if (!in) {
      const auto it = grid.find(key(at(c[0]), at(c[1]), at(c[2])));
      in = it != grid.end() && std::any_of(it->second.begin(), it->second.end(), [&](uint32_t i) { return holds(i, c); });
    }
    if (in) {
      watch[f] = 1;
      ++added;
    }
  }
  return added;
}

// Drops the pairs whose two faces are both input faces, unchanged: those crossings were in the
// input (simplify on a mesh that is not clean), and no guard can undo them.
void drop_inherited(const IndexedMesh& mesh, const SimplifyLevel& level, std::vector<std::pair<uint32_t, uint32_t>>& pairs) {
  auto input_corners = [&](uint32_t f) {
    std::array<uint32_t, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = level.original_index[level.mesh.triangles[3 * std::size_t(f) + k]];
    std::sort(t.begin(), t.end());
    return t;
  };
  std::set<std::array<uint32_t, 3>> asked, present;
  std::vector<uint8_t> lowest(mesh.vertex_count(), 0);  // a first corner of an asked face
  for (const auto& [a, b] : pairs)
    for (const uint32_t f : {a, b}) {
      const std::array<uint32_t, 3> t = input_corners(f);
      asked.insert(t);
      lowest[t[0]] = 1;
    }
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    std::array<uint32_t, 3> t = {mesh.triangles[3 * f], mesh.triangles[3 * f + 1], mesh.triangles[3 * f + 2]};
    if (!lowest[std::min({t[0], t[1], t[2]})]) continue;
    std::sort(t.begin(), t.end());
    if (asked.count(t)) present.insert(t);
  }
  std::erase_if(pairs, [&](const std::pair<uint32_t, uint32_t>& p) {
    return present.count(input_corners(p.first)) && present.count(input_corners(p.second));
  });
}

}  // namespace

SimplifyResult simplify_guarded(const IndexedMesh& mesh, const SimplifyOptions& options, std::ostream* log) {
  SimplifyOptions so = options;
  std::vector<uint8_t> locked = options.lock_seams ? seam_vertices(mesh) : std::vector<uint8_t>();
  if (!locked.empty()) {
    if (options.locked)
      for (std::size_t v = 0; v < locked.size(); ++v) locked[v] |= (*options.locked)[v];
    so.locked = &locked;
  }
  std::vector<uint8_t> watch;
  if (options.watch) watch = *options.watch;
  for (int round = 0;; ++round) {
    so.watch = watch.empty() ? nullptr : &watch;
    SimplifyResult r = simplify_mesh(mesh, so);
    std::vector<std::vector<std::pair<uint32_t, uint32_t>>> found(r.levels.size());
    uint64_t pairs = 0, made = 0, faces = 0;
    for (std::size_t i = 0; i < r.levels.size(); ++i) {
      faces += r.levels[i].mesh.face_count();
      {  // the sides of a texture seam touch along it: no crossing (seam_locks.hpp)
        const auto joined = seams_joined(r.levels[i].mesh, seam_vertices(r.levels[i].mesh));
        found[i] = find_self_intersections(joined ? *joined : r.levels[i].mesh).pairs;
      }
      r.levels[i].intersecting_pairs = static_cast<int64_t>(found[i].size());
      pairs += found[i].size();
      if (!found[i].empty()) drop_inherited(mesh, r.levels[i], found[i]);
      made += found[i].size();
    }
    // More crossings than faces: a soup (an input that is nowhere near clean, whose every face
    // crosses many); watching it would be slow and cannot make it clean.
    if (made == 0 || round == kGuardRounds || made > faces) {
      if (log && round > 0)
        *log << "intersection guard, run " << round + 1 << ": " << r.guarded_faces << " faces watched, "
             << r.rejections.intersection << " collapses rejected, " << pairs << " intersecting pairs left (" << made
             << " made by collapses)\n";
      return r;
    }
    if (watch.empty()) watch.assign(mesh.face_count(), 0);
    uint64_t added = 0;
    for (std::size_t i = 0; i < r.levels.size(); ++i) added += watch_around(mesh, r.levels[i], found[i], watch);
    if (log)
      *log << "intersection guard, run " << round + 1 << ": " << r.guarded_faces << " faces watched, "
           << r.rejections.intersection << " collapses rejected, " << pairs << " intersecting pairs in the levels, "
           << made << " of them made by collapses; " << added << " faces around those watched in the next run\n";
    if (added == 0) return r;  // nothing new to watch: another run would repeat this one
  }
}

}  // namespace gravifix
