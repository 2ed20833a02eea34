#pragma once
// The faces of a written clean mesh that the clusters proved free of intersections among
// themselves (stage 3 of `run`, docs/run.md under "Verify written"), so that the verification
// searches only the pairs with another face. A cluster proves its interior's input faces once its
// clean loop converged (an iteration found nothing left to change); a checksum of their geometry
// follows them from the cluster through the stitch into the file, and the verification takes the
// proof only when the file's faces give the same sum.
#include <cstdint>
#include <cstring>
#include <vector>

namespace gravifix {

/// A face's geometry as one 64-bit value: its three corners' coordinates, bit for bit, in corner
/// order. Summed (mod 2^64) over a set of faces, it names the set: any change of a corner, a
/// face lost, added or pointed at another vertex changes the sum except with chance 2^-64.
inline uint64_t face_geometry_hash(const double* a, const double* b, const double* c) {
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (const double* p : {a, b, c})
    for (int k = 0; k < 3; ++k) {
      uint64_t x;
      std::memcpy(&x, &p[k], sizeof x);
      h ^= x + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
      h ^= h >> 31;
      h *= 0xBF58476D1CE4E5B9ull;
      h ^= h >> 29;
    }
  return h;
}

/// Per face of the clean file (in its order), whether the clusters proved it; and the sum of the
/// proven faces' face_geometry_hash.
struct ProvenFaces {
  std::vector<uint64_t> words;  // bit i: face i of the file
  uint64_t count = 0, hash = 0;
  bool operator[](uint64_t f) const { return (f >> 6) < words.size() && ((words[f >> 6] >> (f & 63)) & 1); }
  void set(uint64_t f) {
    if ((f >> 6) >= words.size()) words.resize((f >> 6) + 1, 0);
    words[f >> 6] |= uint64_t(1) << (f & 63);
  }
};

}  // namespace gravifix
