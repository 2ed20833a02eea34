// The whole-file reader (ascii, both binary byte orders, every scalar type, lists) on arbitrary
// bytes, also through the ascii spill: a typed error or a mesh whose indices are in range, whose
// kept attributes have one record per vertex and face, and which writes back and reads again
// to the same attribute and extra-element bytes.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "core/errors.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"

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
      const gravifix::PropertyBlock &va = d.mesh.attributes, &fa = d.mesh.face_attributes;
      if (va.bytes.size() != nv * va.stride || fa.bytes.size() != d.mesh.face_count() * fa.stride) __builtin_trap();
      if (spill == 0) continue;
      gravifix::WriteOptions wo;
      wo.extra_elements = &d.extra_elements;
      const std::string back = gffuzz::scratch_dir() + "/back.ply";
      gravifix::write_ply(back, d.mesh, wo);
      const gravifix::PlyData b = gravifix::read_ply(back);
      if (!b.mesh.attributes.same_layout(va) || b.mesh.attributes.bytes != va.bytes ||
          b.mesh.face_attributes.bytes != fa.bytes || b.extra_elements.size() != d.extra_elements.size())
        __builtin_trap();
      for (std::size_t e = 0; e < d.extra_elements.size(); ++e)
        if (b.extra_elements[e].bytes != d.extra_elements[e].bytes) __builtin_trap();
    } catch (const gravifix::InputError&) {
    }
  }
  return 0;
}
