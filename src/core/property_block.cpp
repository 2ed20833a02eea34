#include "property_block.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace gravifix {

int PropertyBlock::find(std::string_view name) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == name) return static_cast<int>(i);
  return -1;
}

void PropertyBlock::add(std::string name, PlyScalar type) {
  if (!bytes.empty()) throw std::logic_error("PropertyBlock::add after bytes were stored");
  properties.push_back({std::move(name), type, stride});
  stride += static_cast<uint32_t>(scalar_size(type));
}

PropertyBlock PropertyBlock::layout() const {
  PropertyBlock b;
  b.properties = properties;
  b.stride = stride;
  return b;
}

bool PropertyBlock::same_layout(const PropertyBlock& o) const {
  if (stride != o.stride || properties.size() != o.properties.size()) return false;
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name != o.properties[i].name || properties[i].type != o.properties[i].type) return false;
  return true;
}

namespace {

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
void store(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

bool floating(PlyScalar t) { return t == PlyScalar::float32 || t == PlyScalar::float64; }

}  // namespace

double get_value(const PropertyBlock& L, const uint8_t* item, int p) {
  const uint8_t* at = item + L.properties[p].offset;
  switch (L.properties[p].type) {
    case PlyScalar::int8: return load<int8_t>(at);
    case PlyScalar::uint8: return load<uint8_t>(at);
    case PlyScalar::int16: return load<int16_t>(at);
    case PlyScalar::uint16: return load<uint16_t>(at);
    case PlyScalar::int32: return load<int32_t>(at);
    case PlyScalar::uint32: return load<uint32_t>(at);
    case PlyScalar::float32: return load<float>(at);
    case PlyScalar::float64: return load<double>(at);
  }
  return 0;
}

void set_value(const PropertyBlock& L, uint8_t* item, int p, double v) {
  uint8_t* at = item + L.properties[p].offset;
  switch (L.properties[p].type) {
    case PlyScalar::int8: return store(at, static_cast<int8_t>(v));
    case PlyScalar::uint8: return store(at, static_cast<uint8_t>(v));
    case PlyScalar::int16: return store(at, static_cast<int16_t>(v));
    case PlyScalar::uint16: return store(at, static_cast<uint16_t>(v));
    case PlyScalar::int32: return store(at, static_cast<int32_t>(v));
    case PlyScalar::uint32: return store(at, static_cast<uint32_t>(v));
    case PlyScalar::float32: return store(at, static_cast<float>(v));
    case PlyScalar::float64: return store(at, v);
  }
}

NormalFields normal_fields(const PropertyBlock& L) {
  NormalFields n;
  const char* names[3] = {"nx", "ny", "nz"};
  for (int c = 0; c < 3; ++c) {
    const int p = L.find(names[c]);
    if (p < 0 || !floating(L.properties[p].type)) return NormalFields{};
    n.axis[c] = p;
  }
  return n;
}

PropertyBlock without_property(const PropertyBlock& block, std::string_view name) {
  const int drop = block.find(name);
  if (drop < 0) return block;
  PropertyBlock b;
  for (std::size_t p = 0; p < block.properties.size(); ++p)
    if (int(p) != drop) b.add(block.properties[p].name, block.properties[p].type);
  const uint32_t at = block.properties[drop].offset, size = static_cast<uint32_t>(scalar_size(block.properties[drop].type));
  b.bytes.reserve(block.items() * b.stride);
  for (std::size_t i = 0; i < block.items(); ++i) {
    b.bytes.insert(b.bytes.end(), block.of(i), block.of(i) + at);
    b.bytes.insert(b.bytes.end(), block.of(i) + at + size, block.of(i) + block.stride);
  }
  return b;
}

PropertyBlock provenance_layout(const PropertyBlock& layout) {
  PropertyBlock b = layout.layout();
  if (b.find("input_index") < 0) b.add("input_index", PlyScalar::int32);
  if (b.find("created") < 0) b.add("created", PlyScalar::uint8);
  return b;
}

Provenance::Provenance(const PropertyBlock& layout)
    : layout_(layout), index_(layout.find("input_index")), created_(layout.find("created")) {
  if (index_ < 0 || created_ < 0) throw std::logic_error("Provenance: the layout has no input_index and created");
}

void Provenance::set(uint8_t* item, uint32_t input_index) const {
  const bool made = input_index == UINT32_MAX;
  set_value(layout_, item, index_, made ? -1.0 : double(input_index));
  set_value(layout_, item, created_, made ? 1.0 : 0.0);
}

void add_provenance(PropertyBlock& block, const std::vector<uint32_t>& original) {
  PropertyBlock b = provenance_layout(block);
  b.bytes.assign(original.size() * b.stride, 0);
  const Provenance mark(b);
  for (std::size_t v = 0; v < original.size(); ++v) {
    if (block.stride) std::memcpy(b.of(v), block.of(v), block.stride);
    mark.set(b.of(v), original[v]);
  }
  block = std::move(b);
}

void blend_items(const PropertyBlock& L, const uint8_t* const* from, std::size_t n, uint8_t* out) {
  std::memset(out, 0, L.stride);
  for (std::size_t p = 0; p < L.properties.size(); ++p) {
    if (!floating(L.properties[p].type) || n == 0) continue;
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += get_value(L, from[i], static_cast<int>(p));
    set_value(L, out, static_cast<int>(p), sum / double(n));
  }
  const NormalFields nf = normal_fields(L);
  if (!nf.present()) return;
  double v[3], len2 = 0;
  for (int c = 0; c < 3; ++c) v[c] = get_value(L, out, nf.axis[c]), len2 += v[c] * v[c];
  if (!(len2 > 0)) return;
  const double s = 1 / std::sqrt(len2);
  for (int c = 0; c < 3; ++c) set_value(L, out, nf.axis[c], v[c] * s);
}

}  // namespace gravifix
