#include <cstring>

#include "gravifix/mesh.hpp"

namespace gravifix::api {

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

}  // namespace

std::size_t scalar_size(ScalarType t) {
  switch (t) {
    case ScalarType::int8:
    case ScalarType::uint8: return 1;
    case ScalarType::int16:
    case ScalarType::uint16: return 2;
    case ScalarType::int32:
    case ScalarType::uint32:
    case ScalarType::float32: return 4;
    case ScalarType::float64: return 8;
  }
  return 0;
}

void PropertyBlock::add(std::string name, ScalarType type) {
  properties.push_back({std::move(name), type, stride});
  stride += static_cast<uint32_t>(scalar_size(type));
}

int PropertyBlock::find(std::string_view name) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == name) return static_cast<int>(i);
  return -1;
}

double PropertyBlock::get(std::size_t i, int p) const {
  const uint8_t* at = bytes.data() + i * stride + properties[p].offset;
  switch (properties[p].type) {
    case ScalarType::int8: return load<int8_t>(at);
    case ScalarType::uint8: return load<uint8_t>(at);
    case ScalarType::int16: return load<int16_t>(at);
    case ScalarType::uint16: return load<uint16_t>(at);
    case ScalarType::int32: return load<int32_t>(at);
    case ScalarType::uint32: return load<uint32_t>(at);
    case ScalarType::float32: return load<float>(at);
    case ScalarType::float64: return load<double>(at);
  }
  return 0;
}

void PropertyBlock::set(std::size_t i, int p, double v) {
  uint8_t* at = bytes.data() + i * stride + properties[p].offset;
  switch (properties[p].type) {
    case ScalarType::int8: return store(at, static_cast<int8_t>(v));
    case ScalarType::uint8: return store(at, static_cast<uint8_t>(v));
    case ScalarType::int16: return store(at, static_cast<int16_t>(v));
    case ScalarType::uint16: return store(at, static_cast<uint16_t>(v));
    case ScalarType::int32: return store(at, static_cast<int32_t>(v));
    case ScalarType::uint32: return store(at, static_cast<uint32_t>(v));
    case ScalarType::float32: return store(at, static_cast<float>(v));
    case ScalarType::float64: return store(at, v);
  }
}

}  // namespace gravifix::api
