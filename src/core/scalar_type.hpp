#pragma once
// The scalar types of a PLY property (the file format's, also the type of every raw attribute a
// mesh carries: core/property_block.hpp).
#include <cstddef>
#include <cstdint>

namespace gravifix {

enum class PlyScalar : uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

/// Size in bytes of one value of the type.
constexpr std::size_t scalar_size(PlyScalar t) {
  switch (t) {
    case PlyScalar::int8:
    case PlyScalar::uint8: return 1;
    case PlyScalar::int16:
    case PlyScalar::uint16: return 2;
    case PlyScalar::int32:
    case PlyScalar::uint32:
    case PlyScalar::float32: return 4;
    case PlyScalar::float64: return 8;
  }
  return 0;
}

}  // namespace gravifix
