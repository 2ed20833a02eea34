#pragma once
// The synthetic data's randomness: one splitmix64 generator and two lattice hashes of our own,
// because std:: distributions differ between library versions and every generated mesh and file
// must be bit-identical on every machine.
#include <cstdint>

namespace gravifix::sample {

/// splitmix64's finaliser: a bijective 64-bit mix.
constexpr uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ull;

/// One step of splitmix64: advances `state` and returns its next output.
constexpr uint64_t splitmix64(uint64_t& state) { return mix64(state += kGolden); }

/// The top 53 bits of h as a double in [0, 1).
constexpr double to_unit(uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

/// A hash of the lattice point (a, b) under `key`, as the in-core scan sample draws it.
constexpr uint64_t lattice_hash(uint64_t key, uint64_t a, uint64_t b) {
  uint64_t s = key ^ (a * kGolden) ^ (b * 0xC2B2AE3D27D4EB4Full);
  return splitmix64(s);
}

/// The streamed sherd's (bench/gen_scan) hash of (a, b) under `key`: a is mixed on its own first.
/// Its files were made with it, so it stays beside the other rather than replacing it.
constexpr uint64_t lattice_hash_premixed(uint64_t key, uint64_t a, uint64_t b) {
  return mix64(key ^ mix64(a + kGolden) ^ (b * 0xC2B2AE3D27D4EB4Full));
}

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : state_(seed) {}
  /// A generator whose state is the mixed seed (the streamed sherd's), so nearby seeds start far apart.
  static Rng mixed(uint64_t seed) { return Rng(mix64(seed ^ 0x6A09E667F3BCC909ull)); }

  uint64_t next() { return splitmix64(state_); }
  double uniform() { return to_unit(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform in [0, n), n > 0 (multiply-shift; the bias is far below anything a test sees).
  uint64_t below(uint64_t n) {
    const unsigned __int128 p = static_cast<unsigned __int128>(next()) * n;
    return static_cast<uint64_t>(p >> 64);
  }
  /// Uniform in [0, n) from the output's top 32 bits only (the scan sample's layout draws these).
  uint32_t below32(uint32_t n) { return static_cast<uint32_t>(((next() >> 32) * n) >> 32); }

 private:
  uint64_t state_;
};

}  // namespace gravifix::sample
