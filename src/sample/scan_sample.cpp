// The in-core synthetic sherd (make_scan_sample) and the thin plate (make_thin_plate).
#include "scan_sample.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "mesh/vec3.hpp"
#include "noise.hpp"
#include "outline.hpp"
#include "random.hpp"

namespace gravifix {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Fixed physical size (mm): rows/cols change only the sampling, so one seed is one fragment at
// every resolution and the tests at small sizes speak for the large ones.
constexpr double kWidth = 120.0;  // outer arc length at kRefRadius
constexpr double kHeight = 115.0;
constexpr double kThickness = 7.0;
constexpr double kRefRadius = 115.0;
constexpr double kTheta0 = -0.5 * kWidth / kRefRadius;
constexpr uint32_t kMinRows = 16;
constexpr uint32_t kMinCols = 32;

constexpr double kGrooveHalfWidth = 0.35;  // walls no steeper than ~1.3, so cells on them stay fat
constexpr double kGrooveDepth = 0.3;

constexpr uint32_t kDefectSlots = 7;
constexpr uint32_t kDefectFaces = 14;
constexpr uint32_t kIslandVertices = 9;

using sample::jag_weight;
using sample::lattice_hash;
using sample::Rng;
using sample::smoothstep;
using sample::splitmix64;
using sample::to_unit;
using sample::ValueNoise;
using Outline = sample::Outline<4>;

// One side's outline sampled per grid line.
struct Side {
  std::vector<double> base, jag;
  void sample(const Outline& o, uint32_t n, double length_mm) {
    base.resize(n + 1);
    jag.resize(n + 1);
    for (uint32_t k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      base[k] = o.base(t);
      jag[k] = o.jag(t * length_mm);
    }
  }
};

// Where the face's grid lands in (arc length s, height z), given its four sides.
struct FaceOutline {
  Side bottom, top, left, right;
};

// An incision's centre line z = z0 + slope * (s - s_mid) + amp * sin(wavenumber * s + phase) for s
// in [s_begin, s_end], in the outer face's (arc length, height) coordinates.
struct Groove {
  double z0 = 0, slope = 0, s_mid = 0, amp = 0, wavenumber = 0, phase = 0, s_begin = 0, s_end = 0;
};

// Holes and defects each get one slot of a coarse grid over the outer face, so none touch.
// Slot centres span [kSlotLo, kSlotLo + kSlotSpan] of the face and move by up to kSlotJitter of a
// slot; adjacent centres stay at least kSlotCells grid cells apart, enough for a one-vertex hole
// beside a crack.
constexpr double kSlotLo = 0.1, kSlotSpan = 0.8, kSlotJitter = 0.05;
constexpr double kSlotCells = 6.5;

struct Layout {
  uint32_t rows = 0;    // R: quads along the height
  uint32_t arc = 0;     // C: quads across each face
  uint32_t layers = 0;  // T: quads across the wall on the broken edge
  uint32_t ring = 0;    // L = 2C + 2T vertices around one horizontal ring of the shell
  uint32_t slots_u = 0, slots_v = 0;
};

Layout make_layout(const ScanSampleOptions& options) {
  Layout lay;
  const uint32_t need = options.holes + kDefectSlots;
  lay.slots_u = 2;
  lay.slots_v = 1;
  while (lay.slots_u * lay.slots_v < need) {
    if (lay.slots_u == lay.slots_v)
      ++lay.slots_u;
    else
      ++lay.slots_v;
  }
  const double per_slot = kSlotCells / (kSlotSpan * (1.0 - 2.0 * kSlotJitter));
  const auto min_rows = static_cast<uint32_t>(std::ceil(per_slot * lay.slots_v));
  const auto min_arc = static_cast<uint32_t>(std::ceil(per_slot * lay.slots_u));
  lay.rows = std::max({options.rows, kMinRows, min_rows});
  uint32_t half = std::max(options.cols, kMinCols) / 2;
  for (;; ++half) {
    // Split each half ring between face and broken edge in proportion to their widths, so the
    // broken-edge cells are as square as the face cells.
    const double layers = std::round(half * kThickness / (kWidth + kThickness));
    lay.layers = std::max<uint32_t>(1, static_cast<uint32_t>(layers));
    lay.arc = half - lay.layers;
    if (lay.arc >= min_arc) break;
  }
  lay.ring = 2 * half;
  return lay;
}

uint64_t closed_faces(const Layout& lay) {
  return 2ull * lay.rows * lay.ring + 4ull * lay.layers * lay.arc;
}

// Both triangulations (global emission and the local hole windows) must agree, so the diagonal
// choice lives in one place. Alternating diagonals keep the cells free of a shear bias.
bool even_diagonal(uint32_t r, uint32_t k) {
  return ((r + k) & 1u) == 0;
}

// Corners a b c d counter-clockwise; returns the two triangles.
std::array<std::array<uint32_t, 3>, 2> split_quad(bool even, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  if (even) return {{{a, b, c}, {a, c, d}}};
  return {{{a, b, d}, {b, c, d}}};
}

struct Site {
  uint32_t r = 0;  // ring
  uint32_t i = 0;  // column of the outer face
};

// The faces cut from the outer face around one hole, in a window of quads.
struct HoleCut {
  uint32_t r0 = 0, r1 = 0, i0 = 0, i1 = 0;                                  // quads [r0, r1) x [i0, i1)
  std::vector<uint8_t> cut;                                                 // two triangles per quad
  uint32_t touched_r0 = 0, touched_r1 = 0, touched_i0 = 0, touched_i1 = 0;  // corners of cut faces
  bool covers(uint32_t r, uint32_t i) const { return r >= r0 && r < r1 && i >= i0 && i < i1; }
  bool is_cut(uint32_t r, uint32_t i, int t) const {
    return cut[2 * (static_cast<std::size_t>(r - r0) * (i1 - i0) + (i - i0)) + t] != 0;
  }
};

// Reserved but untouched vector storage: ask for transparent huge pages before the first touch.
// On virtual machines 4 KiB first-touch faults cost more than computing the sample (27M faces:
// ~5 s instead of ~2.5 s); elsewhere this is a harmless hint.
template <class T>
void prefer_huge_pages([[maybe_unused]] std::vector<T>& v) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<uintptr_t>(v.data() + v.size());
  const auto end = reinterpret_cast<uintptr_t>(v.data() + v.capacity());
  const uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1), hi = end & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
}

struct Sample {
  Vec3 p;
  Vec3 rgb;
};

class Generator {
 public:
  explicit Generator(const ScanSampleOptions& options);
  IndexedMesh build();

 private:
  // Geometry of the three parts of the shell.
  Sample outer_sample(uint32_t r, uint32_t i) const;
  Sample inner_sample(uint32_t r, uint32_t i) const;
  Sample edge_sample(const Vec3& outer, const Vec3& inner, double w, const Vec3& rough_dir, double along_mm,
                     uint64_t tag) const;
  double groove_profile(double s, double z) const;
  void face_coordinates(const FaceOutline& f, uint32_t r, uint32_t i, double& s, double& z) const;
  double grain(uint64_t tag, uint64_t a, uint64_t b) const {
    return 2.0 * to_unit(lattice_hash(grain_key_, (tag << 40) ^ a, b)) - 1.0;
  }

  void plan_sites();
  HoleCut cut_hole(Site centre, double radius_mm) const;
  void fill_ring(uint32_t r);
  void fill_caps();
  void emit_tube();
  void emit_caps();
  void add_defects();

  uint32_t tube(uint32_t r, uint32_t k) const {
    const uint32_t base = ring_start_[r] + k;
    const auto& gone = removed_[r];
    if (gone.empty()) return base;
    return base - static_cast<uint32_t>(std::lower_bound(gone.begin(), gone.end(), k) - gone.begin());
  }
  uint32_t cap(bool top, uint32_t i, uint32_t j) const;
  void append(const Sample& smp);
  uint32_t append_like(uint32_t colour_from, Vec3 p);  // a new vertex with another's colour
  Vec3 pos(uint32_t v) const {
    return {mesh_.positions[3ull * v], mesh_.positions[3ull * v + 1], mesh_.positions[3ull * v + 2]};
  }
  void set_pos(uint32_t v, Vec3 p);
  void tri(uint32_t a, uint32_t b, uint32_t c) {
    mesh_.triangles.push_back(a);
    mesh_.triangles.push_back(b);
    mesh_.triangles.push_back(c);
  }
  // Outward frame of the outer face at a site, from its grid neighbours.
  void site_frame(Site s, Vec3& n, Vec3& tu, Vec3& tv) const;

  ScanSampleOptions options_;
  Layout lay_;
  double h_row_ = 1, h_col_ = 1, h_max_ = 1;
  double groove_half_width_ = kGrooveHalfWidth;
  // mm over which incisions fade in from the broken edge, and fracture roughness from the
  // sherd's corner lines: a displacement across a crease shears the thin cells beside it.
  double crease_fade_ = 1.0;

  FaceOutline outer_, inner_;
  // Jag weights per row (bottom, top sides) and per column (left, right sides).
  std::vector<double> fade_bottom_, fade_top_, fade_left_, fade_right_;
  std::array<double, 6> phase_{};
  std::array<double, 4> wave_{};  // two oblique wave vectors (s, z)
  std::vector<Groove> grooves_;
  ValueNoise bump_noise_, inner_noise_, thick_noise_, rough_noise_;
  ValueNoise tone_noise_, tone_fine_, cloud_noise_, core_noise_;
  uint64_t grain_key_ = 0;

  std::vector<HoleCut> holes_;
  std::vector<std::vector<uint32_t>> removed_;  // per ring: sorted ring positions cut by holes
  std::vector<uint32_t> ring_start_;
  std::array<uint32_t, 2> cap_base_{};
  uint32_t extra_base_ = 0;

  // Defect sites.
  Site dup_, zero_, repeat_, fin_, pierce_, island_, crack_;
  uint32_t crack_i0_ = 0, crack_i1_ = 0;  // crack vertices: columns (crack_i0_, crack_i1_)
  uint32_t zero_face_ = UINT32_MAX;       // face split by the zero-area defect

  IndexedMesh mesh_;
};

Generator::Generator(const ScanSampleOptions& options) : options_(options), lay_(make_layout(options)) {
  h_row_ = kHeight / lay_.rows;
  h_col_ = kWidth / lay_.arc;
  h_max_ = std::max(h_row_, h_col_);
  // A groove narrower than the grid would break into dots; at coarse sizes it is widened to be seen.
  groove_half_width_ = std::max(kGrooveHalfWidth, 0.8 * h_max_);
  crease_fade_ = std::max(1.0, 2.0 * h_max_);

  // Separate streams, so e.g. the number of holes does not move the geometry.
  uint64_t seed_state = options.seed;
  Rng geo(splitmix64(seed_state));
  const uint64_t noise_key = splitmix64(seed_state);

  const Outline bottom(geo, 6.0, 0.25), top(geo, 6.0, 0.25), left(geo, 6.0, 0.25), right(geo, 6.0, 0.25);
  const Outline bottom_in = bottom.slanted(geo, 1.5), top_in = top.slanted(geo, 1.5);
  const Outline left_in = left.slanted(geo, 1.5), right_in = right.slanted(geo, 1.5);
  const uint32_t C = lay_.arc, R = lay_.rows;
  outer_.bottom.sample(bottom, C, kWidth);
  outer_.top.sample(top, C, kWidth);
  outer_.left.sample(left, R, kHeight);
  outer_.right.sample(right, R, kHeight);
  inner_.bottom.sample(bottom_in, C, kWidth);
  inner_.top.sample(top_in, C, kWidth);
  inner_.left.sample(left_in, R, kHeight);
  inner_.right.sample(right_in, R, kHeight);
  fade_bottom_.resize(R + 1);
  fade_top_.resize(R + 1);
  for (uint32_t r = 0; r <= R; ++r) {
    fade_bottom_[r] = jag_weight(r * h_row_);
    fade_top_[r] = jag_weight((R - r) * h_row_);
  }
  fade_left_.resize(C + 1);
  fade_right_.resize(C + 1);
  for (uint32_t i = 0; i <= C; ++i) {
    fade_left_[i] = jag_weight(i * h_col_);
    fade_right_[i] = jag_weight((C - i) * h_col_);
  }

  for (double& p : phase_) p = geo.uniform(0.0, kTwoPi);
  for (int w = 0; w < 2; ++w) {
    const double angle = geo.uniform(0.3, 1.3) * (w == 0 ? 1.0 : -1.0);
    const double k = kTwoPi / (w == 0 ? geo.uniform(16.0, 20.0) : geo.uniform(10.0, 12.0));
    wave_[2 * w] = k * std::cos(angle);
    wave_[2 * w + 1] = k * std::sin(angle);
  }

  // Two wheel lines, a combed wave between the shoulder lines and the belly, one oblique stroke.
  const double z_line = 80.0 + geo.uniform(-3.0, 3.0);
  grooves_.push_back({z_line, 0.0, 60.0, 0.5, kTwoPi / 90.0, geo.uniform(0.0, kTwoPi), -20.0, 140.0});
  grooves_.push_back({z_line - 5.5 + geo.uniform(-0.5, 0.5), 0.0, 60.0, 0.5, kTwoPi / 90.0,
                      geo.uniform(0.0, kTwoPi), -20.0, 140.0});
  grooves_.push_back({55.0 + geo.uniform(-3.0, 3.0), 0.0, 60.0, 5.0, kTwoPi / geo.uniform(24.0, 28.0),
                      geo.uniform(0.0, kTwoPi), 10.0, 110.0});
  grooves_.push_back({28.0 + geo.uniform(-3.0, 3.0), 0.3, 60.0, 0.0, 0.0, 0.0, 30.0 + geo.uniform(-4.0, 4.0),
                      90.0 + geo.uniform(-4.0, 4.0)});

  bump_noise_ = ValueNoise(lattice_hash(noise_key, 1, 0), 4.5);
  inner_noise_ = ValueNoise(lattice_hash(noise_key, 2, 0), 6.0);
  thick_noise_ = ValueNoise(lattice_hash(noise_key, 3, 0), 25.0);
  rough_noise_ = ValueNoise(lattice_hash(noise_key, 4, 0), 1.2);
  tone_noise_ = ValueNoise(lattice_hash(noise_key, 5, 0), 14.0);
  tone_fine_ = ValueNoise(lattice_hash(noise_key, 6, 0), 3.0);
  cloud_noise_ = ValueNoise(lattice_hash(noise_key, 7, 0), 22.0);
  core_noise_ = ValueNoise(lattice_hash(noise_key, 8, 0), 5.0);
  grain_key_ = lattice_hash(noise_key, 9, 0);
}

// Surface of revolution about z: a convex belly (profile curvature radius ~170 mm).
struct Frame {
  Vec3 p, n;
};
Frame vessel(double s, double z) {
  const double theta = kTheta0 + s / kRefRadius;
  const double c = std::cos(theta), sn = std::sin(theta);
  const double dz = z - 45.0;
  const double radius = 118.0 - 0.003 * dz * dz;
  const double slope = -0.006 * dz;
  const double inv = 1.0 / std::sqrt(1.0 + slope * slope);
  return {{radius * c, radius * sn, z}, {c * inv, sn * inv, -slope * inv}};
}

void Generator::face_coordinates(const FaceOutline& f, uint32_t r, uint32_t i, double& s, double& z) const {
  const double u = static_cast<double>(i) / lay_.arc, v = static_cast<double>(r) / lay_.rows;
  // The top and bottom jags also fade towards the left and right sides, so at the corners only one
  // side's jags shear the cells.
  const double corner = (1.0 - fade_left_[i]) * (1.0 - fade_right_[i]);
  s = kWidth * u + (1.0 - u) * f.left.base[r] + u * f.right.base[r] + fade_left_[i] * f.left.jag[r] +
      fade_right_[i] * f.right.jag[r];
  z = kHeight * v + (1.0 - v) * f.bottom.base[i] + v * f.top.base[i] +
      corner * (fade_bottom_[r] * f.bottom.jag[i] + fade_top_[r] * f.top.jag[i]);
}

double Generator::groove_profile(double s, double z) const {
  double best = 0;
  const double hw = groove_half_width_;
  for (const Groove& g : grooves_) {
    if (s < g.s_begin || s > g.s_end) continue;
    const double line = g.z0 + g.slope * (s - g.s_mid);
    if (std::abs(z - line) > g.amp + hw) continue;
    double centre = line, deriv = g.slope;
    if (g.amp != 0) {
      const double arg = g.wavenumber * s + g.phase;
      centre += g.amp * std::sin(arg);
      deriv += g.amp * g.wavenumber * std::cos(arg);
    }
    // Vertical offset scaled to the normal distance; fine while the curve's radius >> groove width.
    const double d = std::abs(z - centre) / std::sqrt(1.0 + deriv * deriv);
    if (d >= hw) continue;
    const double q = 1.0 - (d / hw) * (d / hw);
    const double taper = smoothstep(g.s_begin, g.s_begin + 2.0, s) * smoothstep(g.s_end, g.s_end - 2.0, s);
    best = std::max(best, q * q * taper);
  }
  return best;
}

constexpr Vec3 kTerracotta{184.0, 98.0, 62.0};
constexpr Vec3 kInnerTone{170.0, 92.0, 61.0};
constexpr Vec3 kFiringCloud{105.0, 82.0, 68.0};
constexpr Vec3 kGreyCore{126.0, 111.0, 102.0};

Sample Generator::outer_sample(uint32_t r, uint32_t i) const {
  double s, z;
  face_coordinates(outer_, r, i, s, z);
  const Frame f = vessel(s, z);
  // Incisions stop just short of the broken edge: there the wall's cross-section cells are too
  // thin to take the notch without shearing into slivers.
  const double edge_mm =
      std::min({r * h_row_, (lay_.rows - r) * h_row_, i * h_col_, (lay_.arc - i) * h_col_});
  const double g = groove_profile(s, z) * smoothstep(0.0, crease_fade_, edge_mm);
  // Wheel rilling along the height, two oblique smoothing waves, and fine lumps.
  const double bump = 0.09 * std::sin(kTwoPi * z / 6.5 + phase_[0]) +
                      0.10 * std::sin(wave_[0] * s + wave_[1] * z + phase_[1]) +
                      0.07 * std::sin(wave_[2] * s + wave_[3] * z + phase_[2]) + 0.10 * bump_noise_(s, z);
  Sample out;
  out.p = f.p + f.n * (bump - kGrooveDepth * g);

  const double tone = 1.0 + 0.09 * tone_noise_(s, z) + 0.04 * tone_fine_(s, z);
  Vec3 c = kTerracotta * tone;
  c = lerp(c, kFiringCloud, 0.55 * smoothstep(0.25, 0.8, cloud_noise_(s, z)));
  const double jitter = 5.0 * grain(1, r, i);
  c = c + Vec3{jitter, jitter, jitter};
  out.rgb = c * (1.0 - 0.5 * g);  // soil and shadow collect in the incisions
  return out;
}

Sample Generator::inner_sample(uint32_t r, uint32_t i) const {
  double s, z;
  face_coordinates(inner_, r, i, s, z);
  const Frame f = vessel(s, z);
  // The inside keeps stronger throwing ridges than the smoothed outside.
  const double bump = 0.22 * std::sin(kTwoPi * z / 9.0 + phase_[3]) +
                      0.06 * std::sin(kTwoPi * z / 3.7 + phase_[4]) + 0.08 * inner_noise_(s, z);
  const double wall = kThickness + 0.6 * thick_noise_(s, z);
  Sample out;
  out.p = f.p + f.n * (bump - wall);
  const double tone = 1.0 + 0.07 * tone_noise_(s + 500.0, z) + 0.04 * tone_fine_(s + 500.0, z);
  const double jitter = 5.0 * grain(2, r, i);
  out.rgb = kInnerTone * tone + Vec3{jitter, jitter, jitter};
  return out;
}

// A point of the broken edge at fraction w from the outer (0) to the inner (1) face; rough_dir is
// the outward direction scaled by how much roughness this point may take.
Sample Generator::edge_sample(const Vec3& outer, const Vec3& inner, double w, const Vec3& rough_dir,
                              double along_mm, uint64_t tag) const {
  const double bell = 4.0 * w * (1.0 - w);  // no roughness where the edge meets the faces: no crease
  const double across = w * kThickness;
  Sample out;
  out.p = lerp(outer, inner, w) + rough_dir * (0.25 * bell * rough_noise_(along_mm, across));
  // Reduced (grey) core of the fabric, as a fracture of low-fired ware shows.
  const double core = smoothstep(0.35, 0.85, bell + 0.15 * core_noise_(along_mm, across));
  const double jitter =
      6.0 * grain(tag, static_cast<uint64_t>(along_mm * 64.0), static_cast<uint64_t>(across * 64.0));
  out.rgb = lerp(kTerracotta * 1.02, kGreyCore, core) + Vec3{jitter, jitter, jitter};
  return out;
}

// Out of line on purpose: g++ 12.2 at -O2 drops the float round trip for the x/y pair when this is
// inlined and vectorised (measured: 2 of 3 coordinates left unrounded), so it must stay a call.
[[gnu::noinline]] double round_to_float(double x) { return static_cast<double>(static_cast<float>(x)); }

void Generator::set_pos(uint32_t v, Vec3 p) {
  // Float-rounded so a float PLY round-trips the sample exactly.
  double* dst = &mesh_.positions[3ull * v];
  dst[0] = round_to_float(p.x);
  dst[1] = round_to_float(p.y);
  dst[2] = round_to_float(p.z);
}

// Vertices are appended in index order (the layout guarantees it), so each page of the big
// arrays is touched once.
void Generator::append(const Sample& smp) {
  mesh_.positions.insert(mesh_.positions.end(), {0.0, 0.0, 0.0});
  set_pos(static_cast<uint32_t>(mesh_.positions.size() / 3 - 1), smp.p);
  const double rgb[3] = {smp.rgb.x, smp.rgb.y, smp.rgb.z};
  for (double c : rgb) mesh_.colors.push_back(static_cast<uint8_t>(std::lround(std::clamp(c, 0.0, 255.0))));
  mesh_.colors.push_back(255);
}

uint32_t Generator::append_like(uint32_t colour_from, Vec3 p) {
  const auto v = static_cast<uint32_t>(mesh_.positions.size() / 3);
  mesh_.positions.insert(mesh_.positions.end(), {0.0, 0.0, 0.0});
  set_pos(v, p);
  for (int c = 0; c < 4; ++c) mesh_.colors.push_back(mesh_.colors[4ull * colour_from + c]);
  return v;
}

// Grid-vertex boxes (inclusive) that holes and defects occupy.
struct Box {
  int64_t r0, r1, i0, i1;
  bool near(const Box& o, int64_t pad) const {
    return r0 - pad <= o.r1 && o.r0 <= r1 + pad && i0 - pad <= o.i1 && o.i0 <= i1 + pad;
  }
};

void Generator::plan_sites() {
  uint64_t seed_state = options_.seed ^ 0x5CA7C0FFEEull;
  Rng rng(splitmix64(seed_state));
  const uint32_t su = lay_.slots_u, sv = lay_.slots_v;
  const double slot_u = kSlotSpan / su, slot_v = kSlotSpan / sv;
  std::vector<Site> slots;
  for (uint32_t b = 0; b < sv; ++b) {
    for (uint32_t a = 0; a < su; ++a) {
      const double u = kSlotLo + slot_u * (a + 0.5 + rng.uniform(-kSlotJitter, kSlotJitter));
      const double v = kSlotLo + slot_v * (b + 0.5 + rng.uniform(-kSlotJitter, kSlotJitter));
      Site s;
      s.r = std::clamp<uint32_t>(static_cast<uint32_t>(std::lround(v * lay_.rows)), 3, lay_.rows - 3);
      s.i = std::clamp<uint32_t>(static_cast<uint32_t>(std::lround(u * lay_.arc)), 3, lay_.arc - 3);
      slots.push_back(s);
    }
  }
  for (std::size_t k = slots.size(); k > 1; --k)
    std::swap(slots[k - 1], slots[rng.below32(static_cast<uint32_t>(k))]);

  std::size_t next = options_.holes;  // holes take the first slots, placed after the defects
  dup_ = slots[next++];
  zero_ = slots[next++];
  repeat_ = slots[next++];
  fin_ = slots[next++];
  pierce_ = slots[next++];
  island_ = slots[next++];
  crack_ = slots[next++];
  const uint32_t run = std::max<uint32_t>(4, static_cast<uint32_t>(std::lround(5.0 / h_col_)));
  crack_i0_ = crack_.i > run / 2 + 1 ? crack_.i - run / 2 : 1;
  crack_i1_ = std::min(crack_i0_ + run, lay_.arc - 1);

  // Every vertex a defect uses or changes, with the faces around them (so disjoint boxes share
  // nothing). Reserved whether or not defects are on, so the holes are the same either way.
  const auto around = [](Site s, int64_t dr0, int64_t dr1, int64_t di0, int64_t di1) {
    return Box{int64_t{s.r} + dr0, int64_t{s.r} + dr1, int64_t{s.i} + di0, int64_t{s.i} + di1};
  };
  const auto reach = static_cast<int64_t>(std::ceil(3.2 / std::min(h_row_, h_col_)));  // piercing span
  std::vector<Box> taken = {
      around(dup_, -1, 2, -1, 2),
      around(zero_, -1, 2, -1, 2),
      around(repeat_, -1, 1, -1, 2),
      around(fin_, -1, 2, -1, 1),
      around(pierce_, -reach, reach, -reach, reach),
      around(island_, -1, 1, -1, 1),
      Box{int64_t{crack_.r} - 1, int64_t{crack_.r} + 1, int64_t{crack_i0_} - 1, int64_t{crack_i1_} + 1}};
  for (std::size_t a = 0; a < taken.size(); ++a)
    for (std::size_t b = a + 1; b < taken.size(); ++b)
      if (taken[a].near(taken[b], 0)) throw std::logic_error("make_scan_sample: defect slots overlap");

  // A hole that would come within a cell of the broken edge, another hole or a defect shrinks
  // until it fits; the smallest hole is the fan of its centre vertex, which always fits the slots.
  const double slot_mm = std::min(slot_u * kWidth, slot_v * kHeight);
  const Box face{2, int64_t{lay_.rows} - 2, 2, int64_t{lay_.arc} - 2};
  for (uint32_t h = 0; h < options_.holes; ++h) {
    double radius = std::min(std::max(rng.uniform(3.0, 5.5), 1.6 * h_max_), 0.3 * slot_mm);
    for (;;) {
      HoleCut cut = cut_hole(slots[h], radius);
      const Box box{cut.touched_r0, cut.touched_r1, cut.touched_i0, cut.touched_i1};
      const bool inside = box.r0 >= face.r0 && box.r1 <= face.r1 && box.i0 >= face.i0 && box.i1 <= face.i1;
      bool clear = inside;
      for (const Box& t : taken) clear = clear && !box.near(t, 1);
      if (clear) {
        taken.push_back(box);
        holes_.push_back(std::move(cut));
        break;
      }
      if (radius < 0.1 * h_max_) throw std::logic_error("make_scan_sample: no room for a hole");
      radius *= 0.75;
    }
  }
}

HoleCut Generator::cut_hole(Site centre, double radius_mm) const {
  const uint32_t er = static_cast<uint32_t>(std::ceil(radius_mm / h_row_)) + 2;
  const uint32_t ec = static_cast<uint32_t>(std::ceil(radius_mm / h_col_)) + 2;
  HoleCut h;
  // Keep the window off the broken edge: the hole must stay inside the outer face.
  h.r0 = centre.r > er + 1 ? centre.r - er : 1;
  h.r1 = std::min(centre.r + er, lay_.rows - 1);
  h.i0 = centre.i > ec + 1 ? centre.i - ec : 1;
  h.i1 = std::min(centre.i + ec, lay_.arc - 1);
  const uint32_t nr = h.r1 - h.r0, nc = h.i1 - h.i0, vw = nc + 1;
  const std::size_t nv = static_cast<std::size_t>(nr + 1) * vw;

  // The centre is a grid vertex, so even a hole smaller than a cell removes something.
  std::vector<uint8_t> gone(nv, 0);
  for (uint32_t y = 0; y <= nr; ++y) {
    for (uint32_t x = 0; x <= nc; ++x) {
      const double dr = (static_cast<double>(h.r0 + y) - centre.r) * h_row_;
      const double dc = (static_cast<double>(h.i0 + x) - centre.i) * h_col_;
      gone[static_cast<std::size_t>(y) * vw + x] = dr * dr + dc * dc < radius_mm * radius_mm;
    }
  }
  std::vector<std::array<uint32_t, 3>> tris;
  tris.reserve(2ull * nr * nc);
  for (uint32_t y = 0; y < nr; ++y) {
    for (uint32_t x = 0; x < nc; ++x) {
      const uint32_t a = y * vw + x;
      const auto two = split_quad(even_diagonal(h.r0 + y, h.i0 + x), a, a + 1, a + vw + 1, a + vw);
      tris.push_back(two[0]);
      tris.push_back(two[1]);
    }
  }
  h.cut.assign(tris.size(), 0);
  for (std::size_t t = 0; t < tris.size(); ++t)
    h.cut[t] = gone[tris[t][0]] || gone[tris[t][1]] || gone[tris[t][2]];

  // A rim vertex touched by the cut at two places would pinch the boundary into a figure eight;
  // cutting its whole fan instead keeps one simple loop. Repeat until no vertex has more than two
  // boundary edges.
  std::vector<std::pair<uint64_t, uint8_t>> edges;
  std::vector<uint8_t> boundary_edges(nv);
  for (;;) {
    edges.clear();
    for (std::size_t t = 0; t < tris.size(); ++t) {
      for (int e = 0; e < 3; ++e) {
        const uint32_t p = tris[t][e], q = tris[t][(e + 1) % 3];
        edges.emplace_back((static_cast<uint64_t>(std::min(p, q)) << 32) | std::max(p, q), h.cut[t]);
      }
    }
    std::sort(edges.begin(), edges.end());
    std::fill(boundary_edges.begin(), boundary_edges.end(), 0);
    for (std::size_t e = 0; e + 1 < edges.size(); ++e) {
      if (edges[e].first == edges[e + 1].first && edges[e].second != edges[e + 1].second) {
        ++boundary_edges[edges[e].first >> 32];
        ++boundary_edges[edges[e].first & 0xFFFFFFFFu];
      }
    }
    bool changed = false;
    for (std::size_t t = 0; t < tris.size(); ++t) {
      if (h.cut[t]) continue;
      for (uint32_t corner : tris[t]) {
        if (boundary_edges[corner] > 2) {
          h.cut[t] = 1;
          changed = true;
          break;
        }
      }
    }
    if (!changed) break;
  }
  h.touched_r0 = h.touched_i0 = UINT32_MAX;
  for (std::size_t t = 0; t < tris.size(); ++t) {
    if (!h.cut[t]) continue;
    for (uint32_t corner : tris[t]) {
      h.touched_r0 = std::min(h.touched_r0, h.r0 + corner / vw);
      h.touched_r1 = std::max(h.touched_r1, h.r0 + corner / vw);
      h.touched_i0 = std::min(h.touched_i0, h.i0 + corner % vw);
      h.touched_i1 = std::max(h.touched_i1, h.i0 + corner % vw);
    }
  }
  return h;
}

uint32_t Generator::cap(bool top, uint32_t i, uint32_t j) const {
  const uint32_t C = lay_.arc, T = lay_.layers, L = lay_.ring;
  const uint32_t base = ring_start_[top ? lay_.rows : 0];  // end rings are never cut
  if (j == 0) return base + i;
  if (j == T) return base + 2 * C + T - i;
  if (i == C) return base + C + j;
  if (i == 0) return base + (L - j);
  return cap_base_[top ? 1 : 0] + (j - 1) * (C - 1) + (i - 1);
}

void Generator::fill_ring(uint32_t r) {
  const uint32_t C = lay_.arc, T = lay_.layers, L = lay_.ring;
  const Sample o0 = outer_sample(r, 0), oC = outer_sample(r, C);
  const Sample n0 = inner_sample(r, 0), nC = inner_sample(r, C);
  // Broken edges at the two ends of the arc face along the arc, +/- e_theta.
  const Vec3 dir_c = normalized(Vec3{-oC.p.y, oC.p.x, 0.0});
  const Vec3 dir_0 = normalized(Vec3{o0.p.y, -o0.p.x, 0.0});
  const auto& gone = removed_[r];
  std::size_t next_gone = 0;
  const double z_mm = static_cast<double>(r) * h_row_;
  const double fade = smoothstep(0.0, crease_fade_, std::min(r, lay_.rows - r) * h_row_);
  const Vec3 rough_c = dir_c * fade, rough_0 = dir_0 * fade;
  for (uint32_t k = 0; k < L; ++k) {
    if (next_gone < gone.size() && gone[next_gone] == k) {
      ++next_gone;
      continue;
    }
    if (k == 0)
      append(o0);
    else if (k < C)
      append(outer_sample(r, k));
    else if (k == C)
      append(oC);
    else if (k < C + T)
      append(edge_sample(oC.p, nC.p, static_cast<double>(k - C) / T, rough_c, z_mm, 3));
    else if (k == C + T)
      append(nC);
    else if (k < 2 * C + T)
      append(inner_sample(r, 2 * C + T - k));
    else if (k == 2 * C + T)
      append(n0);
    else
      append(edge_sample(o0.p, n0.p, static_cast<double>(L - k) / T, rough_0, z_mm + 1000.0, 4));
  }
}

void Generator::fill_caps() {
  const uint32_t C = lay_.arc, T = lay_.layers;
  for (int top = 0; top < 2; ++top) {
    const Vec3 dir{0.0, 0.0, top ? 1.0 : -1.0};
    const uint32_t base = ring_start_[top ? lay_.rows : 0];
    for (uint32_t j = 1; j < T; ++j) {
      for (uint32_t i = 1; i < C; ++i) {
        const double fade = smoothstep(0.0, crease_fade_, std::min(i, C - i) * h_col_);
        append(edge_sample(pos(base + i), pos(base + 2 * C + T - i), static_cast<double>(j) / T, dir * fade,
                           i * h_col_ + (top ? 2000.0 : 3000.0), 5 + top));
      }
    }
  }
}

void Generator::emit_tube() {
  const uint32_t R = lay_.rows, C = lay_.arc, L = lay_.ring;
  const uint32_t copies = extra_base_;  // crack copies come first among the extra vertices
  std::vector<const HoleCut*> here;
  for (uint32_t r = 0; r < R; ++r) {
    here.clear();
    for (const HoleCut& h : holes_)
      if (r >= h.r0 && r < h.r1) here.push_back(&h);
    const bool crack_row = options_.defects && r == crack_.r;
    const bool plain = here.empty() && !crack_row && removed_[r].empty() && removed_[r + 1].empty() &&
                       !(options_.defects && r == zero_.r);
    if (plain) {
      // The hot path: no holes or defects in this band, indices are plain offsets.
      const uint32_t lo = ring_start_[r], hi = ring_start_[r + 1];
      for (uint32_t k = 0; k < L; ++k) {
        const uint32_t kn = k + 1 == L ? 0 : k + 1;
        const auto two = split_quad(even_diagonal(r, k), lo + k, lo + kn, hi + kn, hi + k);
        tri(two[0][0], two[0][1], two[0][2]);
        tri(two[1][0], two[1][1], two[1][2]);
      }
      continue;
    }
    for (uint32_t k = 0; k < L; ++k) {
      const uint32_t kn = k + 1 == L ? 0 : k + 1;
      // Windows may overlap (their cut faces never do), so a face is cut if any window cuts it.
      bool cut[2] = {false, false};
      if (k < C)
        for (const HoleCut* h : here)
          if (h->covers(r, k))
            for (int t = 0; t < 2; ++t) cut[t] = cut[t] || h->is_cut(r, k, t);
      if (cut[0] && cut[1]) continue;
      uint32_t a = tube(r, k), b = tube(r, kn);
      // Faces above the crack use the copies, so the run of vertices opens into a slit.
      if (crack_row) {
        if (k > crack_i0_ && k < crack_i1_) a = copies + (k - crack_i0_ - 1);
        if (kn > crack_i0_ && kn < crack_i1_) b = copies + (kn - crack_i0_ - 1);
      }
      const auto two = split_quad(even_diagonal(r, k), a, b, tube(r + 1, kn), tube(r + 1, k));
      if (options_.defects && r == zero_.r && k == zero_.i)
        zero_face_ = static_cast<uint32_t>(mesh_.triangles.size() / 3);
      for (int t = 0; t < 2; ++t)
        if (!cut[t]) tri(two[t][0], two[t][1], two[t][2]);
    }
  }
}

void Generator::emit_caps() {
  const uint32_t C = lay_.arc, T = lay_.layers;
  for (int top = 0; top < 2; ++top) {
    for (uint32_t j = 0; j < T; ++j) {
      for (uint32_t i = 0; i < C; ++i) {
        const uint32_t p00 = cap(top, i, j), p10 = cap(top, i + 1, j);
        const uint32_t p11 = cap(top, i + 1, j + 1), p01 = cap(top, i, j + 1);
        // Counter-clockwise seen from outside: +z at the top, -z at the bottom.
        const auto two = top ? split_quad(even_diagonal(i, j), p00, p10, p11, p01)
                             : split_quad(even_diagonal(i, j), p00, p01, p11, p10);
        tri(two[0][0], two[0][1], two[0][2]);
        tri(two[1][0], two[1][1], two[1][2]);
      }
    }
  }
}

void Generator::site_frame(Site s, Vec3& n, Vec3& tu, Vec3& tv) const {
  const Vec3 du = pos(tube(s.r, s.i + 1)) - pos(tube(s.r, s.i - 1));
  const Vec3 dv = pos(tube(s.r + 1, s.i)) - pos(tube(s.r - 1, s.i));
  n = normalized(cross(du, dv));
  tu = normalized(du);
  tv = cross(n, tu);
}

void Generator::add_defects() {
  Vec3 n, tu, tv;

  // (a) The same face again, reversed (double-sided scan patch).
  {
    const Site s = dup_;
    const auto two = split_quad(even_diagonal(s.r, s.i), tube(s.r, s.i), tube(s.r, s.i + 1),
                                tube(s.r + 1, s.i + 1), tube(s.r + 1, s.i));
    tri(two[0][0], two[0][2], two[0][1]);
  }
  // (b) An edge split at its exact midpoint: the far face is kept whole, and a zero-area face
  // (A, B, M) closes the T-junction, so the mesh stays manifold. A and B are snapped to 2^-14 mm so
  // the midpoint, and the collinearity, are exact in float and double.
  {
    const uint32_t a = tube(zero_.r, zero_.i), b = tube(zero_.r, zero_.i + 1);
    const auto snap = [](Vec3 p) {
      const auto q = [](double x) { return std::round(x * 16384.0) / 16384.0; };
      return Vec3{q(p.x), q(p.y), q(p.z)};
    };
    const Vec3 pa = snap(pos(a)), pb = snap(pos(b));
    set_pos(a, pa);
    set_pos(b, pb);
    const uint32_t m = append_like(a, (pa + pb) * 0.5);
    uint32_t* face = &mesh_.triangles[3ull * zero_face_];
    const uint32_t x = face[2];  // the first triangle of a quad always holds its bottom edge a->b
    face[0] = a;
    face[1] = m;
    face[2] = x;
    tri(m, b, x);
    tri(a, b, m);
  }
  // (b') A face with a repeated index.
  tri(tube(repeat_.r, repeat_.i), tube(repeat_.r, repeat_.i), tube(repeat_.r, repeat_.i + 1));
  // (c) A fin: a third face on an edge, standing out of the surface.
  {
    site_frame(fin_, n, tu, tv);
    const uint32_t a = tube(fin_.r, fin_.i), b = tube(fin_.r + 1, fin_.i);
    const uint32_t f = append_like(a, (pos(a) + pos(b)) * 0.5 + n * std::clamp(1.5 * h_max_, 0.8, 2.0));
    tri(a, b, f);
  }
  // (d) A triangle from a surface vertex whose far edge runs from above the surface to below it,
  // so it crosses faces not incident to that vertex. Offsets exceed the bumps and grooves (< 1 mm
  // off the tangent plane over this span) and stay well inside the wall.
  {
    site_frame(pierce_, n, tu, tv);
    const uint32_t c = tube(pierce_.r, pierce_.i);
    const double lateral = std::clamp(3.0 * h_max_, 1.2, 3.0);
    const double depth = std::clamp(1.5 * h_max_, 1.2, 0.3 * kThickness);
    const uint32_t p = append_like(c, pos(c) + tu * lateral + tv * (0.4 * lateral) + n * depth);
    const uint32_t q = append_like(c, pos(c) + tu * lateral - tv * (0.4 * lateral) - n * depth);
    tri(c, p, q);
  }
  // (e) A small patch floating above the surface (scanner noise).
  {
    site_frame(island_, n, tu, tv);
    const uint32_t c = tube(island_.r, island_.i);
    const double step = std::max(0.8 * h_max_, 0.6);
    const Vec3 origin = pos(c) + n * std::max(2.5, 3.0 * h_max_) - tu * step - tv * step;
    const auto first = static_cast<uint32_t>(mesh_.vertex_count());
    for (uint32_t y = 0; y < 3; ++y)
      for (uint32_t x = 0; x < 3; ++x) append_like(c, origin + tu * (x * step) + tv * (y * step));
    for (uint32_t y = 0; y < 2; ++y) {
      for (uint32_t x = 0; x < 2; ++x) {
        const uint32_t a = first + 3 * y + x;
        const auto two = split_quad(even_diagonal(y, x), a, a + 1, a + 4, a + 3);
        tri(two[0][0], two[0][1], two[0][2]);
        tri(two[1][0], two[1][1], two[1][2]);
      }
    }
  }
}

IndexedMesh Generator::build() {
  const uint32_t R = lay_.rows, C = lay_.arc, T = lay_.layers, L = lay_.ring;
  removed_.assign(R + 1, {});
  plan_sites();
  for (const HoleCut& h : holes_) {
    // Vertices no remaining face uses go, so the output has no unreferenced vertices.
    const uint32_t nr = h.r1 - h.r0, nc = h.i1 - h.i0;
    std::vector<uint8_t> used(static_cast<std::size_t>(nr + 1) * (nc + 1), 0);
    for (uint32_t y = 0; y < nr; ++y) {
      for (uint32_t x = 0; x < nc; ++x) {
        const uint32_t a = y * (nc + 1) + x;
        const auto two = split_quad(even_diagonal(h.r0 + y, h.i0 + x), a, a + 1, a + nc + 2, a + nc + 1);
        for (int t = 0; t < 2; ++t)
          if (!h.is_cut(h.r0 + y, h.i0 + x, t))
            for (uint32_t c : two[t]) used[c] = 1;
      }
    }
    // The window's own border always keeps the faces outside it.
    for (uint32_t y = 1; y < nr; ++y)
      for (uint32_t x = 1; x < nc; ++x)
        if (!used[y * (nc + 1) + x]) removed_[h.r0 + y].push_back(h.i0 + x);
  }
  for (auto& row : removed_) {
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
  }
  ring_start_.assign(R + 2, 0);
  for (uint32_t r = 0; r <= R; ++r)
    ring_start_[r + 1] = ring_start_[r] + L - static_cast<uint32_t>(removed_[r].size());
  const uint32_t cap_interior = (C - 1) * (T - 1);
  cap_base_[0] = ring_start_[R + 1];
  cap_base_[1] = cap_base_[0] + cap_interior;
  extra_base_ = cap_base_[1] + cap_interior;
  const uint32_t extra = options_.defects ? (crack_i1_ - crack_i0_ - 1) + 1 + 1 + 2 + kIslandVertices : 0;
  const std::size_t vertices = static_cast<std::size_t>(extra_base_) + extra;

  mesh_.positions.reserve(3 * vertices);
  mesh_.colors.reserve(4 * vertices);
  mesh_.triangles.reserve(3 * (closed_faces(lay_) + (options_.defects ? kDefectFaces : 0)));
  prefer_huge_pages(mesh_.positions);
  prefer_huge_pages(mesh_.colors);
  prefer_huge_pages(mesh_.triangles);
  mesh_.double_precision = false;

  for (uint32_t r = 0; r <= R; ++r) fill_ring(r);
  fill_caps();
  if (options_.defects)
    for (uint32_t k = crack_i0_ + 1; k < crack_i1_; ++k)
      append_like(tube(crack_.r, k), pos(tube(crack_.r, k)));
  emit_tube();
  emit_caps();
  if (options_.defects) add_defects();
  if (mesh_.vertex_count() != vertices) throw std::logic_error("make_scan_sample: vertex layout mismatch");
  return std::move(mesh_);
}

}  // namespace

IndexedMesh make_scan_sample(const ScanSampleOptions& options) {
  return Generator(options).build();
}

uint64_t scan_sample_closed_face_count(const ScanSampleOptions& options) {
  return closed_faces(make_layout(options));
}

ScanSampleOptions scan_sample_options_for_faces(uint64_t target_faces) {
  ScanSampleOptions options;
  // faces ~ 2 * rows * cols * 1.055 with cols = 2 * rows.
  const double rows = std::sqrt(static_cast<double>(target_faces) / (4.0 * 1.055));
  options.rows = std::max<uint32_t>(kMinRows, static_cast<uint32_t>(std::llround(rows)));
  // Faces grow monotonically with cols: bisect for the first count reaching the target, then take
  // whichever neighbour is closer.
  const auto faces_at = [&](uint32_t cols) {
    ScanSampleOptions o = options;
    o.cols = cols;
    return scan_sample_closed_face_count(o);
  };
  uint32_t lo = kMinCols, hi = std::max<uint32_t>(kMinCols, 4 * options.rows + 64);
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo) / 2;
    if (faces_at(mid) < target_faces)
      lo = mid + 1;
    else
      hi = mid;
  }
  const auto distance = [&](uint32_t cols) {
    const uint64_t f = faces_at(cols);
    return f > target_faces ? f - target_faces : target_faces - f;
  };
  options.cols = (lo > kMinCols && distance(lo - 1) <= distance(lo)) ? lo - 1 : lo;
  return options;
}

IndexedMesh make_thin_plate(uint32_t n, double t, uint32_t seed) {
  IndexedMesh m;
  uint64_t state = 0x9e3779b97f4a7c15ull * (seed + 1);
  auto noise = [&] { return 2.0 * to_unit(splitmix64(state)) - 1.0; };  // uniform in [-1, 1)

  for (int side = 0; side < 2; ++side)
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        const double x = -1 + 2.0 * i / (n - 1), y = -1 + 2.0 * j / (n - 1);
        const double z = 0.2 * (x * x + y * y) + 0.01 * std::sin(7 * x + seed) * std::cos(5 * y) +
                         (side ? -t / 2 : t / 2) + 0.15 * t * noise();
        m.positions.insert(m.positions.end(), {x, y, z});
      }
  auto id = [&](int side, uint32_t i, uint32_t j) { return uint32_t(side * n * n + j * n + i); };
  for (uint32_t j = 0; j + 1 < n; ++j)
    for (uint32_t i = 0; i + 1 < n; ++i) {
      const uint32_t a = id(0, i, j), b = id(0, i + 1, j), c = id(0, i, j + 1), d = id(0, i + 1, j + 1);
      m.triangles.insert(m.triangles.end(), {a, b, d, a, d, c});
      const uint32_t e = id(1, i, j), f = id(1, i + 1, j), g = id(1, i, j + 1), h = id(1, i + 1, j + 1);
      m.triangles.insert(m.triangles.end(), {e, h, f, e, g, h});
    }
  std::vector<std::pair<uint32_t, uint32_t>> rim;  // the border, counter-clockwise seen from above
  for (uint32_t i = 0; i + 1 < n; ++i) rim.emplace_back(i, 0);
  for (uint32_t j = 0; j + 1 < n; ++j) rim.emplace_back(n - 1, j);
  for (uint32_t i = n - 1; i > 0; --i) rim.emplace_back(i, n - 1);
  for (uint32_t j = n - 1; j > 0; --j) rim.emplace_back(0, j);
  for (std::size_t k = 0; k < rim.size(); ++k) {
    const auto [i0, j0] = rim[k];
    const auto [i1, j1] = rim[(k + 1) % rim.size()];
    const uint32_t a = id(0, i0, j0), b = id(0, i1, j1), c = id(1, i0, j0), d = id(1, i1, j1);
    m.triangles.insert(m.triangles.end(), {a, c, b, b, c, d});
  }
  return m;
}

}  // namespace gravifix
