#include "local_mesh.hpp"

#include <algorithm>
#include <cstring>
#include <optional>

#include "id_rank.hpp"

namespace gravifix {

PropertyBlock run_attributes(const MappedPly& mesh) {
  return mesh.attribute_layout().empty() ? PropertyBlock{} : provenance_layout(mesh.attribute_layout());
}

LocalMesh local_mesh(const MappedPly& mesh, const FaceRecord* rec, std::size_t n, const std::vector<NewVertex>* created,
                     const PropertyBlock* created_attributes, bool attributes) {
  LocalMesh L;
  uint32_t lo = UINT32_MAX, hi = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) lo = std::min(lo, rec[i].v[k]), hi = std::max(hi, rec[i].v[k]);
  IdRank rank(lo, hi);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) rank.mark(rec[i].v[k]);
  rank.finish();
  std::vector<uint32_t>& gv = L.global_vertex;
  gv = rank.ids();
  IndexedMesh& m = L.mesh;
  m.double_precision = mesh.double_precision();
  m.positions.resize(3 * gv.size());
  if (mesh.has_colors()) m.colors.resize(4 * gv.size());
  if (mesh.has_quality()) m.quality.resize(gv.size());
  if (attributes) m.attributes = run_attributes(mesh);
  PropertyBlock& A = m.attributes;
  A.bytes.resize(gv.size() * A.stride);
  std::optional<Provenance> mark;
  if (A.stride) mark.emplace(A);
  const uint64_t nv = mesh.vertex_count();
  uint64_t next_release = uint64_t(1) << 20;
  for (std::size_t i = 0; i < gv.size(); ++i) {
    // Ids ascend, so the file is read front to back: what is behind goes back every 1M vertex ids
    // (the band's vertices span the whole file, a page each; they would all stay resident).
    if (gv[i] >= next_release) {
      mesh.release_pages();
      next_release = uint64_t(gv[i]) + (uint64_t(1) << 20);
    }
    if (gv[i] >= nv) {
      const NewVertex& x = created->at(gv[i] - nv);
      std::memcpy(&m.positions[3 * i], x.p, sizeof x.p);
      if (mesh.has_colors()) std::memcpy(&m.colors[4 * i], x.rgba, 4);
      if (mesh.has_quality()) m.quality[i] = x.quality;
      if (A.stride) std::memcpy(A.of(i), created_attributes->of(gv[i] - nv), A.stride);
      continue;
    }
    mesh.position(gv[i], &m.positions[3 * i]);
    if (mesh.has_colors()) mesh.color(gv[i], &m.colors[4 * i]);
    if (mesh.has_quality()) m.quality[i] = mesh.quality(gv[i]);
    if (A.stride) {
      mesh.attributes(gv[i], A.of(i));
      mark->set(A.of(i), gv[i]);
    }
  }
  m.triangles.resize(3 * n);
  L.global_face.resize(n);
  L.ghost.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k)
      m.triangles[3 * i + k] = rank(rec[i].v[k]);
    L.global_face[i] = rec[i].index();
    L.ghost[i] = rec[i].ghost() ? 1 : 0;
  }
  return L;
}

std::vector<uint8_t> counted_vertices(const LocalMesh& L) {
  const std::size_t nv = L.global_vertex.size();
  std::vector<uint32_t> lowest(nv, UINT32_MAX);
  std::vector<uint8_t> owned(nv, 0);
  for (std::size_t f = 0; f < L.global_face.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = L.mesh.triangles[3 * f + k];
      if (L.global_face[f] < lowest[v]) lowest[v] = L.global_face[f], owned[v] = !L.ghost[f];
    }
  return owned;
}

uint64_t counted_pairs(const LocalMesh& L, const std::vector<std::pair<uint32_t, uint32_t>>& pairs) {
  uint64_t n = 0;
  for (auto [a, b] : pairs) n += !L.ghost[L.global_face[a] < L.global_face[b] ? a : b];
  return n;
}

std::vector<uint32_t> result_vertex_ids(const CleanResult& r, const std::vector<uint32_t>& global_vertex,
                                        std::vector<NewVertex>& created, PropertyBlock* created_attributes) {
  const PropertyBlock& A = r.mesh.attributes;
  const bool attributes = created_attributes && !A.empty();
  std::vector<uint32_t> gid(r.mesh.vertex_count());
  std::vector<uint8_t> taken(global_vertex.size(), 0);
  for (std::size_t u = 0; u < gid.size(); ++u) {
    const uint32_t o = r.original_vertex[u];
    if (o != kNoVertex && !taken[o]) {
      taken[o] = 1;
      gid[u] = global_vertex[o];
      continue;
    }
    NewVertex x{};
    std::memcpy(x.p, &r.mesh.positions[3 * u], sizeof x.p);
    if (r.mesh.has_colors()) std::memcpy(x.rgba, &r.mesh.colors[4 * u], 4);
    else x.rgba[0] = x.rgba[1] = x.rgba[2] = x.rgba[3] = 255;
    x.quality = r.mesh.quality.empty() ? 0.0f : r.mesh.quality[u];
    gid[u] = OutFace::kNewVertex | static_cast<uint32_t>(created.size());
    created.push_back(x);
    if (attributes) {
      created_attributes->append_from(A, u);
      if (o == kNoVertex) Provenance(A).set(created_attributes->of(created_attributes->items() - 1), UINT32_MAX);
    }
  }
  return gid;
}

}  // namespace gravifix
