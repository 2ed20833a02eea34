// Shuffled copies and noisy refinements of a mesh.
#include "mesh_variants.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>
#include <vector>

#include "mesh/vec3.hpp"

namespace gravifix {
namespace {

uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::vector<double> vertex_normals(const IndexedMesh& m) {
  std::vector<double> n(m.positions.size(), 0.0);
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* t = &m.triangles[3 * f];
    const Vec3 a = vec3_at(m.positions.data(), t[0]);
    const Vec3 x = cross(vec3_at(m.positions.data(), t[1]) - a, vec3_at(m.positions.data(), t[2]) - a);
    for (int k = 0; k < 3; ++k) {  // area-weighted
      double* p = &n[3 * std::size_t(t[k])];
      p[0] += x.x, p[1] += x.y, p[2] += x.z;
    }
  }
  for (std::size_t v = 0; v < m.vertex_count(); ++v) {
    double* p = &n[3 * v];
    const double l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (l > 0)
      for (int j = 0; j < 3; ++j) p[j] /= l;
  }
  return n;
}

// One midpoint subdivision with normal noise; the noise of an edge's vertex depends on the seed,
// the level and the edge's endpoints only, so it does not depend on the face order.
IndexedMesh refine_once(const IndexedMesh& in, double noise, uint64_t seed, int level) {
  const std::vector<double> n = vertex_normals(in);
  IndexedMesh out;
  out.double_precision = in.double_precision;
  out.positions = in.positions;
  out.colors = in.colors;
  std::unordered_map<uint64_t, uint32_t> mid;
  mid.reserve(in.triangles.size());
  auto midpoint = [&](uint32_t a, uint32_t b) {
    const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    auto [it, fresh] = mid.emplace(key, uint32_t(out.positions.size() / 3));
    if (!fresh) return it->second;
    const double* pa = &in.positions[3 * std::size_t(a)];
    const double* pb = &in.positions[3 * std::size_t(b)];
    const double len = std::sqrt((pa[0] - pb[0]) * (pa[0] - pb[0]) + (pa[1] - pb[1]) * (pa[1] - pb[1]) +
                                 (pa[2] - pb[2]) * (pa[2] - pb[2]));
    const double u = double(mix64(key ^ mix64(seed * 131 + level)) >> 11) * 0x1.0p-53;  // [0, 1)
    const double d = (2 * u - 1) * noise * len;
    double dir[3], l = 0;
    for (int k = 0; k < 3; ++k) {
      dir[k] = n[3 * std::size_t(a) + k] + n[3 * std::size_t(b) + k];
      l += dir[k] * dir[k];
    }
    l = l > 0 ? std::sqrt(l) : 1;
    for (int k = 0; k < 3; ++k) out.positions.push_back(0.5 * (pa[k] + pb[k]) + d * dir[k] / l);
    if (in.has_colors()) out.colors.insert(out.colors.end(), &in.colors[4 * std::size_t(a)], &in.colors[4 * std::size_t(a)] + 4);
    return it->second;
  };
  out.triangles.reserve(4 * in.triangles.size());
  for (std::size_t f = 0; f < in.face_count(); ++f) {
    const uint32_t a = in.triangles[3 * f], b = in.triangles[3 * f + 1], c = in.triangles[3 * f + 2];
    const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    for (uint32_t v : {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca}) out.triangles.push_back(v);
  }
  return out;
}

}  // namespace

IndexedMesh shuffled_copy(const IndexedMesh& in, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::size_t nv = in.vertex_count(), nf = in.face_count();
  std::vector<uint32_t> to(nv);  // old vertex -> new vertex
  std::iota(to.begin(), to.end(), 0u);
  std::shuffle(to.begin(), to.end(), rng);
  std::vector<uint32_t> face_order(nf);
  std::iota(face_order.begin(), face_order.end(), 0u);
  std::shuffle(face_order.begin(), face_order.end(), rng);
  IndexedMesh out;
  out.double_precision = in.double_precision;
  out.positions.resize(in.positions.size());
  if (in.has_colors()) out.colors.resize(in.colors.size());
  if (!in.quality.empty()) out.quality.resize(in.quality.size());
  for (std::size_t v = 0; v < nv; ++v) {
    std::copy_n(&in.positions[3 * v], 3, &out.positions[3 * std::size_t(to[v])]);
    if (in.has_colors()) std::copy_n(&in.colors[4 * v], 4, &out.colors[4 * std::size_t(to[v])]);
    if (!in.quality.empty()) out.quality[to[v]] = in.quality[v];
  }
  out.triangles.resize(in.triangles.size());
  if (!in.face_flags.empty()) out.face_flags.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    const std::size_t f = face_order[i];
    const int r = static_cast<int>(rng() % 3);
    for (int k = 0; k < 3; ++k) out.triangles[3 * i + k] = to[in.triangles[3 * f + (k + r) % 3]];
    if (!in.face_flags.empty()) out.face_flags[i] = in.face_flags[f];
  }
  return out;
}

IndexedMesh noisy_refinement(const IndexedMesh& mesh, int levels, double noise, uint64_t seed) {
  IndexedMesh m = mesh;
  m.quality.clear();  // a scanner's confidence has no value at a new vertex
  m.face_flags.clear();
  for (int l = 0; l < levels; ++l) m = refine_once(m, noise, seed, l);
  return m;
}

}  // namespace gravifix
