// The out-of-core reader of `run` (random access to vertices, streamed faces) on arbitrary bytes:
// a typed error or positions and triangles with indices in range, and one face attribute record
// per triangle.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_common.hpp"
#include "core/errors.hpp"
#include "stream/mapped_ply.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string path = gffuzz::as_file(data, size, "mapped.ply");
  try {
    gravifix::MappedPly m(path, gffuzz::scratch_dir());
    const uint64_t nv = m.vertex_count();
    double p[3];
    uint8_t rgba[4];
    std::vector<uint8_t> a(m.attribute_layout().stride);
    for (uint64_t v = 0; v < nv && v < 100000; ++v) {
      m.position(v, p);
      m.color(v, rgba);
      (void)m.quality(v);
      m.attributes(v, a.data());
    }
    (void)m.extra_elements();
    uint64_t triangles = 0, with_attributes = 0;
    if (m.has_faces()) {
      m.for_each_triangle_block([&](uint64_t, const uint32_t* t, std::size_t n) {
        for (std::size_t i = 0; i < 3 * n; ++i)
          if (t[i] >= nv) __builtin_trap();
        triangles += n;
      }, 64);
      // The face attributes name the same triangles, one record each (run's FaceAttributeTable).
      m.for_each_face_attribute_block([&](const uint8_t*, std::size_t n) { with_attributes += n; }, 64);
      if (!m.face_attribute_layout().empty() && with_attributes != triangles) __builtin_trap();
    }
    m.check_unchanged();
  } catch (const gravifix::InputError&) {
  }
  return 0;
}
