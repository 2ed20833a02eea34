#include "convert.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gravifix::api::detail {

namespace {

// The public and internal scalar types list the PLY types in the same order.
static_assert(static_cast<int>(ScalarType::float64) == static_cast<int>(PlyScalar::float64));

// A block's layout is consistent (offsets follow the sizes, bytes one record per item) and its
// names are writable PLY names that no field of the mesh already writes.
void check_block(const api::PropertyBlock& b, std::size_t items, const std::string& what,
                 std::initializer_list<std::string_view> reserved) {
  auto fail = [&](const std::string& why) { throw std::invalid_argument(what + ": " + why); };
  uint32_t offset = 0;
  for (std::size_t i = 0; i < b.properties.size(); ++i) {
    const Property& p = b.properties[i];
    if (static_cast<int>(p.type) > static_cast<int>(ScalarType::float64)) fail("property " + p.name + " has no valid type");
    if (p.name.empty() || std::any_of(p.name.begin(), p.name.end(), [](char c) { return c <= ' ' || c > '~'; }))
      fail("property name '" + p.name + "' is empty or has a space or a non-printable character");
    if (std::find(reserved.begin(), reserved.end(), p.name) != reserved.end())
      fail("property " + p.name + " is written from the mesh's own field");
    for (std::size_t j = 0; j < i; ++j)
      if (b.properties[j].name == p.name) fail("property " + p.name + " appears twice");
    if (p.offset != offset) fail("property " + p.name + " is at offset " + std::to_string(p.offset) + ", not " + std::to_string(offset));
    offset += static_cast<uint32_t>(scalar_size(p.type));
  }
  if (b.stride != offset) fail("stride is " + std::to_string(b.stride) + ", the properties' sizes sum to " + std::to_string(offset));
  if (b.bytes.size() != std::size_t(b.stride) * items)
    fail("holds " + std::to_string(b.bytes.size()) + " bytes, not " + std::to_string(b.stride) + " per item for " +
         std::to_string(items) + " items");
}

gravifix::PropertyBlock to_internal(api::PropertyBlock&& b) {
  gravifix::PropertyBlock out;
  for (const Property& p : b.properties) out.add(p.name, static_cast<PlyScalar>(p.type));
  out.bytes = std::move(b.bytes);
  return out;
}

api::PropertyBlock to_public(gravifix::PropertyBlock&& b) {
  api::PropertyBlock out;
  for (const BlockProperty& p : b.properties) out.add(p.name, static_cast<ScalarType>(p.type));
  out.bytes = std::move(b.bytes);
  return out;
}

}  // namespace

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
  if (!m.quality.empty() && m.quality.size() != nv)
    fail("quality holds " + std::to_string(m.quality.size()) + " values for " + std::to_string(nv) + " vertices");
  check_block(m.vertex_properties, nv, what + ": vertex_properties",
              {"x", "y", "z", "red", "green", "blue", "alpha", "quality"});
  check_block(m.face_properties, nf, what + ": face_properties", {"vertex_indices", "vertex_index", "filled"});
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
  im.quality = std::move(m.quality);
  im.attributes = to_internal(std::move(m.vertex_properties));
  im.face_attributes = to_internal(std::move(m.face_properties));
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
  m.quality = std::move(im.quality);
  m.vertex_properties = to_public(std::move(im.attributes));
  m.face_properties = to_public(std::move(im.face_attributes));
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
