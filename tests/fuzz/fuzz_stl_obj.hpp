#pragma once
// Shared by the STL and OBJ harnesses: the bytes as a file of that extension, read whole
// (read_ply, which converts it first) and out of core (MappedPly): a typed error or a mesh whose
// indices are in range, and either way no spill or side file left in the scratch folder.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "fuzz_common.hpp"
#include "core/errors.hpp"
#include "stream/mapped_ply.hpp"
#include "stream/ply_reader.hpp"

namespace gffuzz {

inline void only_input_left(const std::string& input) {
  for (const auto& e : std::filesystem::directory_iterator(scratch_dir()))
    if (e.path().string() != input) __builtin_trap();  // a spill, side file or partial output left
}

inline void read_converted(const uint8_t* data, std::size_t size, const char* name) {
  const std::string path = as_file(data, size, name);
  for (bool strict : {false, true}) {
    gravifix::ReadOptions o;
    o.temp_dir = scratch_dir();
    o.strict_indices = strict;
    try {
      const gravifix::PlyData d = gravifix::read_ply(path, o);
      const std::size_t nv = d.mesh.vertex_count();
      for (uint32_t i : d.mesh.triangles)
        if (i >= nv) __builtin_trap();  // the reader drops out-of-range faces
    } catch (const gravifix::InputError&) {
    }
    only_input_left(path);
  }
  try {
    const gravifix::MappedPly m(path, scratch_dir());
    m.for_each_triangle_block([&](uint64_t, const uint32_t* t, std::size_t n) {
      for (std::size_t k = 0; k < 3 * n; ++k)
        if (t[k] >= m.vertex_count()) __builtin_trap();
    });
  } catch (const gravifix::InputError&) {
  }
  only_input_left(path);
}

}  // namespace gffuzz
