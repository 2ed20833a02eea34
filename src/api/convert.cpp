#include "convert.hpp"

#include <cmath>
#include <stdexcept>

namespace gravifix::api::detail {

void check_mesh(const Mesh& m, const std::string& what, const MeshRules& rules) {
  auto fail = [&](const std::string& why) { throw std::invalid_argument(what + ": " + why); };
  if (m.positions.size() % 3) fail("positions hold " + std::to_string(m.positions.size()) + " values, not 3 per vertex");
  if (m.triangles.size() % 3) fail("triangles hold " + std::to_string(m.triangles.size()) + " indices, not 3 per face");
  const std::size_t nv = m.vertex_count(), nf = m.face_count();
  if (!m.colors.empty() && m.colors.size() != 4 * nv)
    fail("colors hold " + std::to_string(m.colors.size()) + " values, not 4 (rgba) per vertex for " +
         std::to_string(nv) + " vertices");
  if (!m.filled.empty() && m.filled.size() != nf)
    fail("filled holds " + std::to_string(m.filled.size()) + " flags for " + std::to_string(nf) + " faces");
  if (rules.faces_required && nf == 0) fail("has no faces");
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    if (m.triangles[i] >= nv)
      fail("face " + std::to_string(i / 3) + " uses vertex " + std::to_string(m.triangles[i]) + ", but there are " +
           std::to_string(nv) + " vertices");
  if (rules.finite_required)
    for (std::size_t i = 0; i < m.positions.size(); ++i)
      if (!std::isfinite(m.positions[i])) fail("vertex " + std::to_string(i / 3) + " has a NaN or infinite coordinate");
}

IndexedMesh to_internal(Mesh&& m) {
  IndexedMesh im;
  im.positions = std::move(m.positions);
  im.triangles = std::move(m.triangles);
  im.colors = std::move(m.colors);
  im.face_flags = std::move(m.filled);
  im.double_precision = m.double_precision;
  return im;
}

Mesh to_public(IndexedMesh&& im) {
  Mesh m;
  m.positions = std::move(im.positions);
  m.triangles = std::move(im.triangles);
  m.colors = std::move(im.colors);
  m.filled = std::move(im.face_flags);
  for (uint8_t& f : m.filled) f &= 1;  // bit 0 is the filled flag; the others are internal
  m.double_precision = im.double_precision;
  return m;
}

void Reporter::operator()(const std::string& stage, uint64_t done, uint64_t total, const std::string& message) const {
  if (!callback_) return;
  Progress p;
  p.stage = stage;
  p.done = done;
  p.total = total;
  p.elapsed_seconds = elapsed();
  p.message = message;
  if (!callback_(p)) throw Cancelled();
}

double Reporter::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace gravifix::api::detail
