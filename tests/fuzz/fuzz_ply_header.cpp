// The PLY header parser on arbitrary bytes: a PlyError or a header, nothing else.
#include <cstddef>
#include <cstdint>

#include "core/errors.hpp"
#include "stream/ply_header.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  try {
    const gravifix::PlyHeader h = gravifix::parse_ply_header(reinterpret_cast<const char*>(data), size, "fuzz.ply");
    if (h.body_offset > size) __builtin_trap();  // the body starts inside the bytes given
  } catch (const gravifix::InputError&) {
  }
  return 0;
}
