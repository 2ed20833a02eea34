#include "streamed_distance.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "../mesh/surface_distance.hpp"
#include "../stream/mapped_ply.hpp"

namespace gravifix::report {
namespace {

constexpr std::size_t kRun = 1024;  // points per culling box: about a row of a picture's pixels

struct Box {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  void add(const double* p) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  // Squared distance from the point to the box (0 inside).
  double distance2(const double* p) const {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = p[k] < lo[k] ? lo[k] - p[k] : (p[k] > hi[k] ? p[k] - hi[k] : 0.0);
      d2 += e * e;
    }
    return d2;
  }
  double distance2(const Box& b) const {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = hi[k] < b.lo[k] ? b.lo[k] - hi[k] : (lo[k] > b.hi[k] ? lo[k] - b.hi[k] : 0.0);
      d2 += e * e;
    }
    return d2;
  }
};

constexpr uint32_t kUnseen = UINT32_MAX;

// One block of the file's faces as a compact mesh, its vertices numbered in the order the faces
// first use them. `local` (one entry per vertex of the file, kUnseen outside a call) maps the
// file's ids to the block's and is reset before returning: one pass over the corners, where
// sorting them and searching each (as this did) was a fifth of a 27M-face report's time.
IndexedMesh block_mesh(const MappedPly& in, const uint32_t* tris, std::size_t n, std::vector<uint32_t>& local) {
  std::vector<uint32_t> ids;
  IndexedMesh m;
  m.triangles.resize(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    uint32_t& l = local[tris[i]];
    if (l == kUnseen) {
      l = uint32_t(ids.size());
      ids.push_back(tris[i]);
    }
    m.triangles[i] = l;
  }
  m.positions.resize(3 * ids.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ids.size(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      in.position(ids[i], &m.positions[3 * i]);
      local[ids[i]] = kUnseen;
    }
  });
  return m;
}

}  // namespace

FileDistances distances_to_file_surface(const std::string& path, const std::vector<double>& points,
                                        const std::string& temp_dir, std::size_t block_faces,
                                        const std::vector<double>* bound) {
  const std::size_t np = points.size() / 3, runs = (np + kRun - 1) / kRun;
  std::vector<double> best = bound ? *bound : std::vector<double>(np, INFINITY);
  std::vector<Box> run_box(runs);
  for (std::size_t i = 0; i < np; ++i) run_box[i / kRun].add(&points[3 * i]);
  Box surface;
  MappedPly in(path, temp_dir);
  std::vector<uint32_t> local(in.vertex_count(), kUnseen);
  in.for_each_triangle_block(
      [&](uint64_t, const uint32_t* tris, std::size_t n) {
        const IndexedMesh block = block_mesh(in, tris, n, local);
        Box box;
        bool any = false;
        for (std::size_t f = 0; f < block.face_count(); ++f)
          if (block.finite_face(f)) {
            for (int k = 0; k < 3; ++k) box.add(&block.positions[3 * std::size_t(block.triangles[3 * f + std::size_t(k)])]);
            any = true;
          }
        if (!any) return;
        for (int k = 0; k < 3; ++k) surface.lo[k] = std::min(surface.lo[k], box.lo[k]), surface.hi[k] = std::max(surface.hi[k], box.hi[k]);
        // The points this block could bring closer, with their current minimum as the limit.
        std::vector<uint32_t> which;
        std::vector<double> query, limit;
        for (std::size_t r = 0; r < runs; ++r) {
          const std::size_t end = std::min(np, (r + 1) * kRun);
          double worst = 0;
          for (std::size_t i = r * kRun; i < end; ++i) worst = std::max(worst, best[i]);
          if (run_box[r].distance2(box) >= worst * worst) continue;
          for (std::size_t i = r * kRun; i < end; ++i)
            if (box.distance2(&points[3 * i]) < best[i] * best[i]) {
              which.push_back(uint32_t(i));
              query.insert(query.end(), {points[3 * i], points[3 * i + 1], points[3 * i + 2]});
              limit.push_back(best[i]);
            }
        }
        if (which.empty()) return;
        const SurfaceIndex index(block);
        const std::vector<double> d = index.distances(query, &limit);
        for (std::size_t k = 0; k < which.size(); ++k) best[which[k]] = std::min(best[which[k]], d[k]);
      },
      block_faces);
  in.release_pages();
  FileDistances out;
  out.distance = std::move(best);
  if (surface.lo[0] <= surface.hi[0])
    out.diagonal = std::sqrt((surface.hi[0] - surface.lo[0]) * (surface.hi[0] - surface.lo[0]) +
                             (surface.hi[1] - surface.lo[1]) * (surface.hi[1] - surface.lo[1]) +
                             (surface.hi[2] - surface.lo[2]) * (surface.hi[2] - surface.lo[2]));
  return out;
}

}  // namespace gravifix::report
