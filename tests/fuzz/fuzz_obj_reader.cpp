// Wavefront OBJ (stream/mesh_formats.hpp) on arbitrary bytes: fuzz_stl_obj.hpp.
#include "fuzz_stl_obj.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  gffuzz::read_converted(data, size, "input.obj");
  return 0;
}
