#include "piecewise_simplify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "simplify/guarded_simplify.hpp"
#include "locked_fans.hpp"
#include "mesh/diagnose.hpp"
#include "simplify/qem_simplify.hpp"

namespace gravifix {

namespace {

constexpr uint32_t kNone = 0xFFFFFFFFu;
constexpr uint32_t kShared = 0xFFFFFFFEu;

}  // namespace

PiecewiseResult simplify_in_pieces(const IndexedMesh& mesh, const KdCells& cells, uint64_t target) {
  const auto t0 = std::chrono::steady_clock::now();
  PiecewiseResult R;
  const std::size_t nv = mesh.vertex_count(), nf = mesh.face_count();
  const uint32_t nc = cells.cell_count();
  R.pieces = nc;
  // Faces by cell, and which vertices sit on a wall (used by faces of two cells).
  std::vector<uint32_t> cell_of_face(nf), owner(nv, kNone);
  for (std::size_t f = 0; f < nf; ++f) {
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[a] += mesh.positions[3 * std::size_t(mesh.triangles[3 * f + k]) + a] / 3.0;
    const uint32_t cell = std::isfinite(c[0] + c[1] + c[2]) ? cells.cell_of(c) : 0;
    cell_of_face[f] = cell;
    for (int k = 0; k < 3; ++k) {
      uint32_t& o = owner[mesh.triangles[3 * f + k]];
      o = o == kNone ? cell : (o == cell ? o : kShared);
    }
  }
  std::vector<std::size_t> start(nc + 1, 0);
  for (uint32_t c : cell_of_face) ++start[c + 1];
  for (uint32_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  std::vector<uint32_t> faces(nf);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f) faces[fill[cell_of_face[f]]++] = static_cast<uint32_t>(f);
  }
  std::vector<uint32_t>().swap(cell_of_face);
  uint64_t wall = 0, used = 0;
  for (uint32_t o : owner) wall += o == kShared, used += o != kNone;
  const double free_ratio =
      used > wall ? std::clamp((double(target) - double(wall)) / double(used - wall), 0.0, 1.0) : 1.0;

  std::vector<uint32_t> out_tris;  // input vertex ids
  std::vector<uint8_t> out_flags;
  const PropertyBlock& fa = mesh.face_attributes;
  PropertyBlock out_fa = fa.layout();
  std::vector<uint32_t> local(nv, kNone);
  for (uint32_t c = 0; c < nc; ++c) {
    IndexedMesh P;
    P.face_attributes = fa.layout();
    std::vector<uint32_t> global;
    std::vector<uint8_t> locked;
    uint64_t locked_count = 0;
    for (std::size_t i = start[c]; i < start[c + 1]; ++i) {
      const uint32_t f = faces[i];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.triangles[3 * std::size_t(f) + k];
        if (local[v] == kNone) {
          local[v] = static_cast<uint32_t>(global.size());
          global.push_back(v);
          P.positions.insert(P.positions.end(), &mesh.positions[3 * std::size_t(v)], &mesh.positions[3 * std::size_t(v)] + 3);
          locked.push_back(owner[v] == kShared);
          locked_count += owner[v] == kShared;
        }
        P.triangles.push_back(local[v]);
      }
      P.face_flags.push_back(mesh.face_flags.empty() ? 0 : mesh.face_flags[f]);
      if (!fa.empty()) P.face_attributes.append_from(fa, f);
    }
    for (uint32_t v : global) local[v] = kNone;
    if (global.empty()) continue;
    const uint64_t piece_target =
        locked_count + static_cast<uint64_t>(std::llround(free_ratio * double(global.size() - locked_count)));
    bool simplified = false;
    if (piece_target < global.size()) {
      // Fans of a wall vertex split apart (locked_fans.hpp); copies count as vertices in the target.
      const std::optional<std::vector<uint32_t>> copies = manifold_with_locked_copies(P, locked);
      if (!copies) {
        ++R.pieces_not_manifold;  // QEM needs a manifold: the global pass gets it as it is
      } else {
        for (uint32_t v : *copies) global.push_back(global[v]);
        R.wall_vertex_copies += copies->size();
        SimplifyOptions so;
        so.targets = {std::max<uint64_t>(piece_target, locked_count + 4) + copies->size()};
        so.locked = &locked;
        SimplifyResult sr = simplify_guarded(P, so);  // guarded where collapses would cross
        if (!sr.levels.empty()) {
          const SimplifyLevel& lv = sr.levels.front();
          for (std::size_t f = 0; f < lv.mesh.face_count(); ++f) {
            for (int k = 0; k < 3; ++k) out_tris.push_back(global[lv.original_index[lv.mesh.triangles[3 * f + k]]]);
            out_flags.push_back(lv.mesh.face_flags.empty() ? 0 : lv.mesh.face_flags[f]);
            if (!fa.empty()) out_fa.append_from(lv.mesh.face_attributes, f);  // the level's rule (SimplifyLevel)
          }
          simplified = true;
          ++R.pieces_simplified;
        }
      }
    }
    if (!simplified) {
      for (std::size_t f = 0; f < P.face_count(); ++f) {
        for (int k = 0; k < 3; ++k) out_tris.push_back(global[P.triangles[3 * f + k]]);
        out_flags.push_back(P.face_flags[f]);
        if (!fa.empty()) out_fa.append_from(P.face_attributes, f);
      }
    }
  }
  // Compact: the surviving vertices in their input order.
  std::vector<uint32_t>().swap(faces);
  std::vector<uint32_t>& id = local;  // reused: input vertex -> output vertex
  std::fill(id.begin(), id.end(), kNone);
  for (uint32_t v : out_tris) id[v] = 0;
  IndexedMesh& M = R.mesh;
  M.double_precision = mesh.double_precision;
  M.attributes = mesh.attributes.layout();
  for (std::size_t v = 0; v < nv; ++v) {
    if (id[v] == kNone) continue;
    id[v] = static_cast<uint32_t>(R.original_index.size());
    R.original_index.push_back(static_cast<uint32_t>(v));
    M.positions.insert(M.positions.end(), &mesh.positions[3 * v], &mesh.positions[3 * v] + 3);
    if (mesh.has_colors()) M.colors.insert(M.colors.end(), &mesh.colors[4 * v], &mesh.colors[4 * v] + 4);
    if (!mesh.quality.empty()) M.quality.push_back(mesh.quality[v]);
    if (!mesh.attributes.empty()) M.attributes.append_from(mesh.attributes, v);
  }
  for (uint32_t& v : out_tris) v = id[v];
  M.triangles = std::move(out_tris);
  M.face_flags = std::move(out_flags);
  M.face_attributes = std::move(out_fa);
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace gravifix
