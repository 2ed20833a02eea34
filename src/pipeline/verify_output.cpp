#include "verify_output.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "local_mesh.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/union_find.hpp"
#include "partition.hpp"

namespace gravifix {

uint64_t count_edge_loops(const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  std::vector<uint32_t> ends;
  for (auto [a, b] : edges) ends.push_back(a), ends.push_back(b);
  std::sort(ends.begin(), ends.end());
  ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
  UnionFind uf(ends.size());
  auto at = [&](uint32_t v) { return static_cast<uint32_t>(std::lower_bound(ends.begin(), ends.end(), v) - ends.begin()); };
  for (auto [a, b] : edges) uf.unite(at(a), at(b));
  uint64_t n = 0;
  for (uint32_t i = 0; i < ends.size(); ++i) n += uf.find(i) == i;
  return n;
}

OutputCheck verify_mesh_file(const std::string& path, uint32_t clusters, const std::string& folder,
                             const std::vector<std::pair<uint32_t, uint32_t>>& native_edges, const ProvenFaces* proven) {
  const auto t0 = std::chrono::steady_clock::now();
  OutputCheck out;
  MappedPly mesh(path, folder);
  PartitionOptions po;
  po.clusters = clusters;
  po.weld = false;
  po.name = "verify";
  Partition part = partition_mesh(mesh, po, folder);
  const uint32_t nc = part.cells->cell_count();
  out.clusters = nc;
  MeshDiagnosis& d = out.diagnosis;
  d.vertices = mesh.vertex_count();
  d.faces = part.stats.triangles;
  std::mutex merge;
  std::vector<std::pair<uint32_t, uint32_t>> boundary;  // global ids
  uint64_t proven_read = 0, proven_hash = 0;  // the file's proven faces, each counted in its owner cell
  // Each cell isolated: a thread waiting inside a cell's parallel loops must not start another
  // cell (the cells in memory at once are what the budget planned).
  tbb::parallel_for(uint32_t(0), nc, [&](uint32_t c) { tbb::this_task_arena::isolate([&] {
    const std::vector<char> bytes = part.chunks->read(c);
    const LocalMesh L = local_mesh(mesh, reinterpret_cast<const FaceRecord*>(bytes.data()), bytes.size() / sizeof(FaceRecord),
                                   nullptr, nullptr, false);
    if (L.global_face.empty()) return;
    const std::vector<uint8_t> cv = counted_vertices(L);
    std::vector<uint8_t> cf(L.ghost.size());
    for (std::size_t f = 0; f < cf.size(); ++f) cf[f] = !L.ghost[f];
    std::vector<std::pair<uint32_t, uint32_t>> be;
    DiagnoseScope scope;
    scope.counted_vertex = &cv;
    scope.counted_face = &cf;
    scope.boundary_edges = &be;
    const MeshDiagnosis x = diagnose_mesh(L.mesh, nullptr, &scope);
    // Pairs of two proven faces are not searched; a pair with one is, wherever its other face is
    // (a cell holds every face that could meet one of its own).
    uint64_t cell_proven = 0, cell_hash = 0;
    std::vector<uint8_t> open;
    bool closed = false;
    if (proven) {
      open.resize(L.global_face.size());
      const double* P = L.mesh.positions.data();
      const uint32_t* T = L.mesh.triangles.data();
      for (std::size_t f = 0; f < open.size(); ++f) {
        open[f] = !(*proven)[L.global_face[f]];
        closed |= !open[f];
        if (open[f] || L.ghost[f]) continue;
        ++cell_proven;
        cell_hash += face_geometry_hash(&P[3 * std::size_t(T[3 * f])], &P[3 * std::size_t(T[3 * f + 1])],
                                        &P[3 * std::size_t(T[3 * f + 2])]);
      }
    }
    const uint64_t si = counted_pairs(L, closed ? find_self_intersections_touching(L.mesh, open).pairs
                                               : find_self_intersections(L.mesh).pairs);
    std::lock_guard<std::mutex> lock(merge);
    proven_read += cell_proven;
    proven_hash += cell_hash;
    add_scoped_counts(d, x);
    out.intersecting_pairs += si;
    for (auto [a, b] : be) {
      const uint32_t ga = L.global_vertex[a], gb = L.global_vertex[b];
      boundary.push_back({std::min(ga, gb), std::max(ga, gb)});  // undirected, as the natives
    }
  }); });
  part.chunks.reset();
  // Global joins: shells (counted by the partition's pass), loops over the boundary edges.
  d.shells = part.stats.shells;
  for (uint64_t v = 0; v < mesh.vertex_count(); ++v) d.unreferenced_vertices += part.vertex_owner[v] == kVertexUnused;
  d.boundary_loops = count_edge_loops(boundary);
  d.bbox_diagonal = std::sqrt((part.bounds.hi[0] - part.bounds.lo[0]) * (part.bounds.hi[0] - part.bounds.lo[0]) +
                              (part.bounds.hi[1] - part.bounds.lo[1]) * (part.bounds.hi[1] - part.bounds.lo[1]) +
                              (part.bounds.hi[2] - part.bounds.lo[2]) * (part.bounds.hi[2] - part.bounds.lo[2]));
  d.invalid_vertices = part.stats.nonfinite_vertices;
  std::sort(boundary.begin(), boundary.end());
  out.native_edges = native_edges.size();
  for (const auto& e : native_edges) out.native_edges_missing += !std::binary_search(boundary.begin(), boundary.end(), e);
  mesh.release_pages();
  if (proven) {
    out.proof_matched = proven_read == proven->count && proven_hash == proven->hash;
    if (!out.proof_matched) {
      // The file does not hold the faces the clusters proved (or not as they proved them): the
      // proof says nothing about it, and every pair is searched.
      OutputCheck full = verify_mesh_file(path, clusters, folder, native_edges, nullptr);
      full.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return full;
    }
    out.proven_faces = proven_read;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace gravifix
