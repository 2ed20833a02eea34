// The whole-file reader (ascii, both binary byte orders, every scalar type, lists) on arbitrary
// bytes, also through the ascii spill: a typed error or a mesh whose indices are in range.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = gffuzz::as_file(data, size, "reader.ply");
  for (uint64_t spill : {uint64_t(256) << 20, uint64_t(0)}) {
    gravifix::ReadOptions o;
    o.ascii_spill_bytes = spill;
    o.temp_dir = gffuzz::scratch_dir();
    try {
      const gravifix::PlyData d = gravifix::read_ply(path, o);
      const std::size_t nv = d.mesh.vertex_count();
      for (uint32_t i : d.mesh.triangles)
        if (i >= nv) __builtin_trap();  // the reader drops out-of-range faces
    } catch (const gravifix::InputError&) {
    }
  }
  return 0;
}
