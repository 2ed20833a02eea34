// write_streamed_sherd: the grid, the shape, the plan of holes and defects, and the writer that
// streams them (the shape is described in streamed_sherd.hpp).
#include "streamed_sherd.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "mesh/vec3.hpp"
#include "noise.hpp"
#include "outline.hpp"
#include "random.hpp"
#include "core/errors.hpp"

namespace gravifix::sample {
namespace {

static_assert(std::endian::native == std::endian::little, "records are copied in native byte order");

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * kPi;

using gravifix::lerp;
using gravifix::normalized;
using gravifix::Vec3;
using gravifix::sample::jag_weight;
using gravifix::sample::lattice_hash_premixed;
using gravifix::sample::mix64;
using gravifix::sample::Rng;
using gravifix::sample::smoothstep;
using gravifix::sample::StreamedNoise;
using gravifix::sample::to_unit;
using Outline = gravifix::sample::Outline<5>;

// ---------------------------------------------------------------------------------------------
// The grid.

constexpr double kWidth = 120.0;   // outer arc length at kRefRadius
constexpr double kHeight = 115.0;  // rim at z = kHeight
constexpr double kWall = 7.0;
constexpr double kRefRadius = 115.0;
constexpr double kTheta0 = -0.5 * kWidth / kRefRadius;

struct Grid {
  uint32_t V = 0;  // quads across the arc (rings 0 .. V)
  uint32_t C = 0;  // quads up each face
  uint32_t T = 0;  // quads over the rim and across the bottom break
  uint32_t L = 0;  // vertices a ring: 2C + 2T
  double hs = 0;   // cell size across the arc (mm)
  double hz = 0;   // cell size up the faces (mm)
  // Ring positions: outer face k = i (bottom to top), rim k = C + j, inner face k = 2C + T - i,
  // bottom break k = L - j (j = 0 on the outer face, T on the inner one).
  uint32_t inner_k(uint32_t i) const { return 2 * C + T - i; }
};

Grid grid_for(uint64_t faces) {
  // Nearly square cells of size h: F ~ (2 kWidth (2 kHeight + 2 kWall) + 4 kHeight kWall) / h^2.
  const double area = 2.0 * kWidth * (2.0 * kHeight + 2.0 * kWall) + 4.0 * kHeight * kWall;
  const double h = std::sqrt(area / static_cast<double>(faces));
  Grid g;
  g.C = static_cast<uint32_t>(std::max<long long>(16, std::llround(kHeight / h)));
  g.T = static_cast<uint32_t>(std::max<long long>(2, std::llround(kWall / h)));
  g.L = 2 * g.C + 2 * g.T;
  const double v = (static_cast<double>(faces) - 4.0 * g.C * g.T) / (2.0 * g.L);
  g.V = static_cast<uint32_t>(std::max<long long>(16, std::llround(v)));
  g.hs = kWidth / g.V;
  g.hz = kHeight / g.C;
  return g;
}

// ---------------------------------------------------------------------------------------------
// The shape.

// An incision: centre line z = z0 + slope (s - s_mid) + amp sin(wavenumber s + phase), s in (s0, s1).
struct Incision {
  double z0 = 0, slope = 0, s_mid = 0, amp = 0, wavenumber = 0, phase = 0, s0 = 0, s1 = 0;
};

struct Sample {
  Vec3 p;    // position
  Vec3 n;    // the vessel's outward normal at the sample's face point (the outer face's)
  Vec3 up;   // the profile's tangent, towards the rim
  Vec3 rgb;  // 0 .. 255
};

// Surface of revolution about z with a convex belly.
Sample vessel(double s, double z) {
  const double theta = kTheta0 + s / kRefRadius;
  const double c = std::cos(theta), sn = std::sin(theta);
  const double dz = z - 45.0;
  const double radius = 118.0 - 0.003 * dz * dz;
  const double slope = -0.006 * dz;  // d radius / dz
  const double inv = 1.0 / std::sqrt(1.0 + slope * slope);
  Sample f;
  f.p = {radius * c, radius * sn, z};
  f.n = {c * inv, sn * inv, -slope * inv};
  f.up = {slope * c * inv, slope * sn * inv, inv};
  return f;
}

constexpr Vec3 kTerracotta{186.0, 100.0, 63.0};
constexpr Vec3 kInnerTone{168.0, 93.0, 62.0};
constexpr Vec3 kCloud{102.0, 80.0, 66.0};
constexpr Vec3 kGreyCore{124.0, 110.0, 101.0};
constexpr double kGrooveDepth = 0.25;
constexpr double kLipRise = 2.2;   // mm: the rim arches this far above the chord across the wall
constexpr double kSpikeMm = 9.5;   // wall (7 +- 0.6) plus bumps (< 0.5), with room to spare

class Sherd {
 public:
  Sherd(const Grid& g, uint64_t seed) : g_(g) {
    Rng rng = Rng::mixed(seed);
    const Outline left(rng, 5.0, 0.25), right(rng, 5.0, 0.25);
    bottom_ = Outline(rng, 4.0, 0.25);
    for (uint32_t i = 0; i <= g_.C; ++i) {
      const double t = static_cast<double>(i) / g_.C;
      Column c;
      c.t = t;
      c.left_base = left.base(t);
      c.left_jag = left.jag(t * kHeight);
      c.right_base = right.base(t);
      c.right_jag = right.jag(t * kHeight);
      c.bottom_fade = jag_weight(i * g_.hz);
      columns_.push_back(c);
    }
    for (double& p : phase_) p = rng.uniform(0.0, kTwoPi);
    for (int w = 0; w < 2; ++w) {
      const double angle = rng.uniform(0.35, 1.25) * (w == 0 ? 1.0 : -1.0);
      const double k = kTwoPi / (w == 0 ? rng.uniform(15.0, 19.0) : rng.uniform(9.0, 12.0));
      wave_[2 * w] = k * std::cos(angle);
      wave_[2 * w + 1] = k * std::sin(angle);
    }
    // Two wheel-turned lines below the shoulder, a combed wave, one oblique stroke.
    const double line = 82.0 + rng.uniform(-3.0, 3.0);
    incisions_.push_back({line, 0.0, 60.0, 0.4, kTwoPi / 95.0, rng.uniform(0.0, kTwoPi), -20.0, 140.0});
    incisions_.push_back({line - 6.0 + rng.uniform(-0.5, 0.5), 0.0, 60.0, 0.4, kTwoPi / 95.0, rng.uniform(0.0, kTwoPi),
                          -20.0, 140.0});
    incisions_.push_back({57.0 + rng.uniform(-3.0, 3.0), 0.0, 60.0, 4.5, kTwoPi / rng.uniform(22.0, 27.0),
                          rng.uniform(0.0, kTwoPi), 12.0, 108.0});
    incisions_.push_back({30.0 + rng.uniform(-3.0, 3.0), 0.28, 60.0, 0.0, 0.0, 0.0, 32.0 + rng.uniform(-4.0, 4.0),
                          88.0 + rng.uniform(-4.0, 4.0)});
    const double h_max = std::max(g_.hs, g_.hz);
    groove_half_width_ = std::max(0.35, 1.5 * h_max);  // never narrower than the grid can show
    crease_ = std::max(1.0, 2.0 * h_max);
    const auto key = [&](uint64_t n) { return lattice_hash_premixed(seed, 0x5EED, n); };
    bumps_ = StreamedNoise(key(1), 4.5);
    inner_bumps_ = StreamedNoise(key(2), 6.0);
    wall_ = StreamedNoise(key(3), 25.0);
    rough_ = StreamedNoise(key(4), 1.2);
    tone_ = StreamedNoise(key(5), 14.0);
    tone_fine_ = StreamedNoise(key(6), 3.0);
    cloud_ = StreamedNoise(key(7), 22.0);
    core_ = StreamedNoise(key(8), 5.0);
  }

  // Caches what every sample of ring r shares.
  void set_ring(uint32_t r) {
    r_ = r;
    u_ = static_cast<double>(r) / g_.V;
    fade_left_ = jag_weight(r * g_.hs);
    fade_right_ = jag_weight((g_.V - r) * g_.hs);
    bottom_base_ = bottom_.base(u_);
    // The bottom's jags also fade towards the sides, so at a corner only one break's jags shear.
    bottom_jag_ = (1.0 - fade_left_) * (1.0 - fade_right_) * bottom_.jag(u_ * kWidth);
  }

  Sample outer(uint32_t i) const {
    double s, z;
    face_point(i, s, z);
    Sample out = vessel(s, z);
    const double edge_mm = std::min({r_ * g_.hs, (g_.V - r_) * g_.hs, i * g_.hz, (g_.C - i) * g_.hz});
    const double cut = incision(s, z) * smoothstep(0.0, crease_, edge_mm);
    const double bump = 0.08 * std::sin(kTwoPi * z / 6.5 + phase_[0]) +
                        0.09 * std::sin(wave_[0] * s + wave_[1] * z + phase_[1]) +
                        0.06 * std::sin(wave_[2] * s + wave_[3] * z + phase_[2]) + 0.09 * bumps_(s, z);
    out.p = out.p + out.n * (bump - kGrooveDepth * cut);
    Vec3 c = kTerracotta * (1.0 + 0.08 * tone_(s, z) + 0.035 * tone_fine_(s, z));
    c = lerp(c, kCloud, 0.5 * smoothstep(0.2, 0.8, cloud_(s, z)));
    out.rgb = c * (1.0 - 0.45 * cut);  // soil and shadow in the incisions
    return out;
  }

  Sample inner(uint32_t i) const {
    double s, z;
    face_point(i, s, z);
    Sample out = vessel(s, z);
    const double ridges = 0.2 * std::sin(kTwoPi * z / 9.0 + phase_[3]) +
                          0.05 * std::sin(kTwoPi * z / 3.7 + phase_[4]) + 0.07 * inner_bumps_(s, z);
    out.p = out.p + out.n * (ridges - (kWall + 0.6 * wall_(s, z)));
    out.rgb = kInnerTone * (1.0 + 0.07 * tone_(s + 500.0, z) + 0.04 * tone_fine_(s + 500.0, z));
    return out;
  }

  // Rim vertex j (0 < j < T) between the top of the outer face o and of the inner face n: a sine
  // arch over the chord, sampled evenly along the chord. Its rise is blended into the side breaks
  // along the faces only, never across the wall, so their cells next to a face stay registered
  // with that face's bumps.
  Sample rim(const Sample& o, const Sample& n, uint32_t j) const {
    const Vec3 across = normalized(n.p - o.p);
    const Vec3 up = normalized(o.up - across * dot(o.up, across));
    const double w = static_cast<double>(j) / g_.T;
    Sample out = o;
    out.p = lerp(o.p, n.p, w) + up * (kLipRise * std::sin(kPi * w));
    out.rgb = lerp(o.rgb, n.rgb, w) * 1.04;  // worn lighter
    return out;
  }

  // Bottom break vertex j (0 < j < T) from the outer face's foot o to the inner face's n.
  Sample bottom(const Sample& o, const Sample& n, uint32_t j) const {
    const double w = static_cast<double>(j) / g_.T;
    const double along = r_ * g_.hs;
    const Vec3 down = normalized((o.up + n.up) * -0.5);
    Sample out = o;
    out.p = lerp(o.p, n.p, w) + down * (0.3 * bell(w) * rough_(along, w * kWall));
    out.rgb = break_colour(w, along);
    return out;
  }

  // Interior vertex (i, j) of the side break at one end of the tube (ring: that end's ring).
  Sample side(const std::vector<Sample>& ring, bool right_end, uint32_t i, uint32_t j) const {
    const uint32_t C = g_.C, T = g_.T, L = g_.L;
    const double t = static_cast<double>(i) / C, w = static_cast<double>(j) / T;
    const Vec3 o = ring[i].p, n = ring[g_.inner_k(i)].p, b = ring[L - j].p, top = ring[C + j].p;
    const Vec3 o0 = ring[0].p, n0 = ring[g_.inner_k(0)].p, oc = ring[C].p, nc = ring[C + T].p;
    // Coons patch: linear across the wall, plus the bottom's and the rim's bulges blended up the face.
    Vec3 p = lerp(o, n, w) + (b - lerp(o0, n0, w)) * (1.0 - t) + (top - lerp(oc, nc, w)) * t;
    const Vec3 out_dir = normalized(Vec3{-p.y, p.x, 0.0}) * (right_end ? 1.0 : -1.0);  // +-e_theta
    const double along = i * g_.hz + (right_end ? 2000.0 : 1000.0);
    const double fade = smoothstep(0.0, 3.0, std::min(i, C - i) * g_.hz);
    p = p + out_dir * (0.2 * bell(w) * fade * rough_(along, w * kWall));
    Sample out;
    out.p = p;
    out.rgb = break_colour(w, along);
    return out;
  }

 private:
  struct Column {
    double t, left_base, left_jag, right_base, right_jag, bottom_fade;
  };

  static double bell(double w) { return 4.0 * w * (1.0 - w); }

  // Terracotta at the faces, the reduced grey core in the middle of the wall.
  Vec3 break_colour(double w, double along) const {
    const double core = smoothstep(0.35, 0.85, bell(w) + 0.15 * core_(along, w * kWall));
    return lerp(kTerracotta * 1.02, kGreyCore, core);
  }

  // Where grid point (r_, i) of a face lands in (arc length s, height z).
  void face_point(uint32_t i, double& s, double& z) const {
    const Column& c = columns_[i];
    s = kWidth * u_ + (1.0 - u_) * c.left_base + u_ * c.right_base + fade_left_ * c.left_jag +
        fade_right_ * c.right_jag;
    z = (1.0 - c.t) * bottom_base_ + kHeight * c.t + c.bottom_fade * bottom_jag_;
  }

  // 0 .. 1: how deep in an incision (s, z) lies.
  double incision(double s, double z) const {
    double deepest = 0;
    const double hw = groove_half_width_;
    for (const Incision& g : incisions_) {
      if (s <= g.s0 || s >= g.s1) continue;
      double centre = g.z0 + g.slope * (s - g.s_mid), slope = g.slope;
      if (std::abs(z - centre) > g.amp + hw) continue;
      if (g.amp > 0) {
        const double a = g.wavenumber * s + g.phase;
        centre += g.amp * std::sin(a);
        slope += g.amp * g.wavenumber * std::cos(a);
      }
      const double d = std::abs(z - centre) / (hw * std::sqrt(1.0 + slope * slope));
      if (d >= 1.0) continue;
      const double ends = smoothstep(g.s0, g.s0 + 2.0, s) * smoothstep(g.s1, g.s1 - 2.0, s);
      deepest = std::max(deepest, (1.0 - d * d) * (1.0 - d * d) * ends);
    }
    return deepest;
  }

  Grid g_;
  std::vector<Column> columns_;
  Outline bottom_;
  std::vector<Incision> incisions_;
  double phase_[5]{}, wave_[4]{};
  double groove_half_width_ = 0.35, crease_ = 1.0;
  StreamedNoise bumps_, inner_bumps_, wall_, rough_, tone_, tone_fine_, cloud_, core_;
  uint32_t r_ = 0;
  double u_ = 0, fade_left_ = 0, fade_right_ = 0, bottom_base_ = 0, bottom_jag_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The plan: holes, defects, counts and vertex numbering, all O(rings + holes + defects) in size.

struct Run {
  uint32_t lo = 0, hi = 0;  // [lo, hi) along a ring
};

enum class Kind : uint8_t { duplicate_vertex, zero_area, duplicate_face, spike, repeated_index, flipped };
constexpr int kKinds = 6;
constexpr const char* kKindNames[kKinds] = {"duplicate vertices", "zero-area faces (collinear)", "duplicate faces",
                                            "spikes through the wall", "repeated-index faces", "flipped faces"};
constexpr uint32_t kFlipped = 6;

struct Defect {
  uint32_t r = 0, k = 0;  // the site's vertex (r, k) and quad (r, k): corners (r,k) (r+1,k) (r+1,k+1) (r,k+1)
  Kind kind = Kind::duplicate_vertex;
  bool outer = true;  // on the outer face (else the inner)
  uint32_t extra = 0;  // its extra vertex (duplicate vertex, midpoint)
  float a[3]{}, b[3]{};  // recorded while writing: the copied vertex / the split edge's ends
  uint8_t rgba[4]{};
};

enum class Role : uint8_t { copy_source, snap_a, snap_b, spike };
struct VertexTouch {
  uint32_t r, k, defect;
  Role role;
};
struct QuadTouch {
  uint32_t r, k, defect;
};

struct Hole {
  bool outer;
  double rc, ic;  // centre in grid units (ring, face column)
  double radius_mm;
};

class Plan {
 public:
  Plan(const Grid& g, uint64_t seed, bool defects) : g_(g), cut_(g.V), removed_(g.V + 1) {
    place_holes(seed);
    if (defects) place_defects(seed);
    ring_start_.assign(g.V + 2, 0);
    uint64_t next = 0;
    for (uint32_t r = 0; r <= g.V; ++r) {
      ring_start_[r] = static_cast<uint32_t>(next);
      uint32_t gone = 0;
      for (const Run& x : removed_[r]) gone += x.hi - x.lo;
      next += g.L - gone;
      removed_vertices_ += gone;
    }
    const uint64_t side = uint64_t{g.C - 1} * (g.T - 1);
    if (next + 2 * side + defects_.size() > INT32_MAX)
      throw std::invalid_argument("gen_scan: too many vertices for int32 indices");
    ring_start_[g.V + 1] = static_cast<uint32_t>(next);
    side_base_[0] = static_cast<uint32_t>(next);
    side_base_[1] = static_cast<uint32_t>(next + side);
    auto extra = static_cast<uint32_t>(next + 2 * side);
    for (Defect& d : defects_)
      if (d.kind == Kind::duplicate_vertex || d.kind == Kind::zero_area) d.extra = extra++;
    vertex_count_ = extra;
    for (const auto& row : cut_)
      for (const Run& x : row) cut_quads_ += x.hi - x.lo;
    face_count_ = 2ull * g.V * g.L - 2ull * cut_quads_ + 4ull * g.C * g.T;
    for (const Defect& d : defects_) {
      ++kind_count_[static_cast<int>(d.kind)];
      if (d.kind == Kind::zero_area) face_count_ += 2;
      if (d.kind == Kind::repeated_index || d.kind == Kind::duplicate_face) face_count_ += 1;
    }
  }

  uint64_t vertex_count() const { return vertex_count_; }
  uint64_t face_count() const { return face_count_; }
  uint64_t cut_quads() const { return cut_quads_; }
  uint64_t removed_vertices() const { return removed_vertices_; }
  const std::vector<Hole>& holes() const { return holes_; }
  uint32_t kind_count(Kind k) const { return kind_count_[static_cast<int>(k)]; }
  std::vector<Defect>& defects() { return defects_; }
  const std::vector<VertexTouch>& vertex_touches() const { return vertex_touches_; }
  const std::vector<QuadTouch>& quad_touches() const { return quad_touches_; }
  const std::vector<Run>& removed(uint32_t r) const { return removed_[r]; }
  const std::vector<Run>& cut(uint32_t r) const { return cut_[r]; }
  uint32_t ring_start(uint32_t r) const { return ring_start_[r]; }

  bool is_cut(uint32_t r, uint32_t k) const {
    for (const Run& x : cut_[r])
      if (k >= x.lo && k < x.hi) return true;
    return false;
  }
  // Output index of ring vertex (r, k) (k < L, not removed).
  uint32_t index(uint32_t r, uint32_t k) const {
    uint32_t v = ring_start_[r] + k;
    for (const Run& x : removed_[r])
      if (x.hi <= k) v -= x.hi - x.lo;
    return v;
  }
  // Output index of side-break grid point (i, j) at the left (ring 0) or right (ring V) end.
  uint32_t side(bool right_end, uint32_t i, uint32_t j) const {
    const uint32_t C = g_.C, T = g_.T, L = g_.L;
    const uint32_t ring = ring_start_[right_end ? g_.V : 0];  // end rings are never cut
    if (j == 0) return ring + i;
    if (j == T) return ring + g_.inner_k(i);
    if (i == C) return ring + C + j;
    if (i == 0) return ring + (L - j);
    return side_base_[right_end ? 1 : 0] + (j - 1) * (C - 1) + (i - 1);
  }

 private:
  void place_holes(uint64_t seed) {
    Rng rng = Rng::mixed(seed ^ 0x401E5ull);
    const double h_max = std::max(g_.hs, g_.hz);
    const struct {
      bool outer;
      double u, t, radius;
    } spec[3] = {{true, 0.30, 0.62, 5.0}, {true, 0.71, 0.30, 3.6}, {false, 0.55, 0.45, 4.4}};
    for (const auto& s : spec) {
      Hole h;
      h.outer = s.outer;
      h.rc = (s.u + rng.uniform(-0.04, 0.04)) * g_.V;
      h.ic = (s.t + rng.uniform(-0.04, 0.04)) * g_.C;
      h.radius_mm = std::max(s.radius * rng.uniform(0.85, 1.15), 2.5 * h_max);
      holes_.push_back(h);
      cut_hole(h);
    }
    // A vertex goes when all four of its quads are cut.
    for (uint32_t r = 1; r < g_.V; ++r) {
      for (const Run& a : cut_[r - 1]) {
        for (const Run& b : cut_[r]) {
          const uint32_t lo = std::max(a.lo, b.lo) + 1, hi = std::min(a.hi, b.hi);
          if (lo < hi) removed_[r].push_back({lo, hi});
        }
      }
      std::sort(removed_[r].begin(), removed_[r].end(), [](Run x, Run y) { return x.lo < y.lo; });
    }
  }

  // The quads of a face whose centres lie within the hole's disk: per quad row, the face columns
  // i with |i + 1/2 - ic| < w(row). Every row tests the same |i + 1/2 - ic| against its own w, so
  // the runs are nested: consecutive runs overlap and the hole's border is one simple loop.
  void cut_hole(const Hole& h) {
    const double R = h.radius_mm;
    const auto r_lo = static_cast<int64_t>(std::floor(h.rc - R / g_.hs)) - 1;
    const auto r_hi = static_cast<int64_t>(std::ceil(h.rc + R / g_.hs)) + 1;
    Run previous{};
    for (int64_t r = r_lo; r <= r_hi; ++r) {
      const double dr = (static_cast<double>(r) + 0.5 - h.rc) * g_.hs;
      if (dr * dr >= R * R) continue;
      const double w = std::sqrt(R * R - dr * dr) / g_.hz;
      Run face{};
      for (auto i = static_cast<int64_t>(std::floor(h.ic - w)) - 1; i <= static_cast<int64_t>(h.ic + w) + 1; ++i) {
        if (std::abs(static_cast<double>(i) + 0.5 - h.ic) >= w) continue;
        if (face.lo == face.hi) face.lo = static_cast<uint32_t>(i);
        face.hi = static_cast<uint32_t>(i + 1);
      }
      if (face.lo == face.hi) continue;
      if (r < 3 || r + 3 > g_.V || face.lo < 3 || face.hi + 3 > g_.C)
        throw std::logic_error("gen_scan: a hole reaches the edge of its face");
      if (previous.lo != previous.hi && std::max(previous.lo, face.lo) >= std::min(previous.hi, face.hi))
        throw std::logic_error("gen_scan: hole rows do not overlap");
      previous = face;
      // Quad k of the inner face lies between face columns i = 2C + T - k - 1 and i + 1.
      const Run k = h.outer ? face : Run{g_.inner_k(face.hi), g_.inner_k(face.lo)};
      cut_[static_cast<uint32_t>(r)].push_back(k);
    }
  }

  // Sites on a lattice over each face (the inner one shifted by half a step up the face, so a
  // spike, which comes out on the other face at its own (r, i), meets no other site there),
  // jittered, kept clear of the holes and of the face's borders.
  void place_defects(uint64_t seed) {
    const uint32_t nu = std::clamp<uint32_t>(g_.V / 12, 1, 28), nt = std::clamp<uint32_t>(g_.C / 12, 1, 28);
    const double h_max = std::max(g_.hs, g_.hz);
    const auto margin = static_cast<uint32_t>(std::max(4.0, std::ceil(3.0 / g_.hz)));
    std::vector<Defect> sites;
    for (int face = 0; face < 2; ++face) {
      const bool outer = face == 0;
      for (uint32_t a = 0; a < nu; ++a) {
        for (uint32_t b = 0; b + (outer ? 0 : 1) < nt; ++b) {
          const uint64_t h = lattice_hash_premixed(seed ^ 0xDEFEC7ull, (uint64_t{a} << 32) | b, face);
          const double ju = 0.16 * (to_unit(h) - 0.5), jt = 0.16 * (to_unit(mix64(h)) - 0.5);
          const double u = (a + 0.5 + ju) / nu, t = (b + (outer ? 0.5 : 1.0) + jt) / nt;
          const auto r = static_cast<uint32_t>(std::lround(u * g_.V));
          const auto i = static_cast<uint32_t>(std::lround(t * g_.C));
          if (r < 3 || r + 4 > g_.V || i < margin || i + margin > g_.C) continue;
          bool clear = true;
          for (const Hole& hole : holes_) {
            const double dr = (r - hole.rc) * g_.hs, di = (i - hole.ic) * g_.hz;
            const double keep = hole.radius_mm + std::max(2.0, 4.0 * h_max);
            clear = clear && dr * dr + di * di >= keep * keep;
          }
          if (!clear) continue;
          Defect d;
          d.r = r;
          d.k = outer ? i : g_.inner_k(i);
          d.outer = outer;
          sites.push_back(d);
        }
      }
    }
    Rng rng = Rng::mixed(seed ^ 0x5A1E5ull);
    for (std::size_t n = sites.size(); n > 1; --n)
      std::swap(sites[n - 1], sites[static_cast<std::size_t>(rng.uniform() * static_cast<double>(n))]);
    for (std::size_t n = 0; n < sites.size(); ++n)
      sites[n].kind = n < kFlipped ? Kind::flipped : static_cast<Kind>((n - kFlipped) % 5);
    std::sort(sites.begin(), sites.end(), [](const Defect& x, const Defect& y) {
      return x.r != y.r ? x.r < y.r : x.k < y.k;
    });
    defects_ = std::move(sites);
    for (uint32_t n = 0; n < defects_.size(); ++n) {
      const Defect& d = defects_[n];
      switch (d.kind) {
        case Kind::duplicate_vertex:
          vertex_touches_.push_back({d.r, d.k, n, Role::copy_source});
          break;
        case Kind::zero_area:
          vertex_touches_.push_back({d.r, d.k, n, Role::snap_a});
          vertex_touches_.push_back({d.r + 1, d.k, n, Role::snap_b});
          break;
        case Kind::spike:
          vertex_touches_.push_back({d.r, d.k, n, Role::spike});
          break;
        default:
          break;
      }
      if (d.kind != Kind::spike) quad_touches_.push_back({d.r, d.k, n});
    }
    std::sort(vertex_touches_.begin(), vertex_touches_.end(), [](const VertexTouch& x, const VertexTouch& y) {
      return x.r != y.r ? x.r < y.r : x.k < y.k;
    });
  }

  Grid g_;
  std::vector<Hole> holes_;
  std::vector<std::vector<Run>> cut_;      // per quad row: runs of quads cut by holes (k)
  std::vector<std::vector<Run>> removed_;  // per ring: runs of vertices no face uses
  std::vector<uint32_t> ring_start_;
  uint32_t side_base_[2]{};
  std::vector<Defect> defects_;
  std::vector<VertexTouch> vertex_touches_;
  std::vector<QuadTouch> quad_touches_;
  uint32_t kind_count_[kKinds]{};
  uint64_t vertex_count_ = 0, face_count_ = 0, cut_quads_ = 0, removed_vertices_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Output: one large buffer, plain fwrite.

class Output {
 public:
  explicit Output(const std::string& path) : path_(path), buffer_(kBufferBytes) {
    file_ = std::fopen(path.c_str(), "wb");
    if (!file_) throw gravifix::IoError(path + ": cannot create: " + std::strerror(errno));
    std::setvbuf(file_, nullptr, _IONBF, 0);  // our buffer is the only one
  }
  ~Output() {
    if (file_) std::fclose(file_);
  }
  Output(const Output&) = delete;
  Output& operator=(const Output&) = delete;

  void bytes(const void* p, std::size_t n) {
    if (used_ + n > buffer_.size()) flush();
    std::memcpy(buffer_.data() + used_, p, n);
    used_ += n;
  }
  void vertex(const float xyz[3], const uint8_t rgba[4]) {
    char rec[16];
    std::memcpy(rec, xyz, 12);
    std::memcpy(rec + 12, rgba, 4);
    bytes(rec, sizeof rec);
    ++vertices_;
  }
  // Vertex records made elsewhere (16 bytes each).
  void vertex_records(const std::vector<char>& recs) {
    flush();
    if (!recs.empty() && std::fwrite(recs.data(), 1, recs.size(), file_) != recs.size())
      throw gravifix::IoError(path_ + ": cannot write: " + std::strerror(errno));
    written_ += recs.size();
    vertices_ += recs.size() / 16;
  }
  void face(uint32_t a, uint32_t b, uint32_t c) {
    char rec[13];
    rec[0] = 3;
    const int32_t idx[3] = {static_cast<int32_t>(a), static_cast<int32_t>(b), static_cast<int32_t>(c)};
    std::memcpy(rec + 1, idx, 12);
    bytes(rec, sizeof rec);
    ++faces_;
  }
  void close() {
    flush();
    const int rc = std::fclose(file_);
    file_ = nullptr;
    if (rc != 0) throw gravifix::IoError(path_ + ": cannot write: " + std::strerror(errno));
  }
  uint64_t vertices() const { return vertices_; }
  uint64_t faces() const { return faces_; }
  uint64_t written() const { return written_ + used_; }

 private:
  static constexpr std::size_t kBufferBytes = std::size_t{4} << 20;
  void flush() {
    if (used_ && std::fwrite(buffer_.data(), 1, used_, file_) != used_)
      throw gravifix::IoError(path_ + ": cannot write: " + std::strerror(errno));
    written_ += used_;
    used_ = 0;
  }
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  uint64_t written_ = 0, vertices_ = 0, faces_ = 0;
};

void to_record(const Sample& s, float xyz[3], uint8_t rgba[4]) {
  xyz[0] = static_cast<float>(s.p.x);
  xyz[1] = static_cast<float>(s.p.y);
  xyz[2] = static_cast<float>(s.p.z);
  const double c[3] = {s.rgb.x, s.rgb.y, s.rgb.z};
  for (int k = 0; k < 3; ++k) rgba[k] = static_cast<uint8_t>(std::clamp(c[k], 0.0, 255.0) + 0.5);
  rgba[3] = 255;
}

// Snapped to 2^-14 mm (|x| < 128 needs 21 bits): the midpoint of two snapped points is a float too.
float snap(float x) {
  return static_cast<float>(std::round(static_cast<double>(x) * 16384.0) / 16384.0);
}

// Triangles of quad corners a b c d (counter-clockwise from outside); the diagonal alternates,
// and the first triangle always holds the edge a -> b.
using Tri = std::array<uint32_t, 3>;
std::array<Tri, 2> split(bool even, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  if (even) return {{{a, b, c}, {a, c, d}}};
  return {{{a, b, d}, {b, c, d}}};
}

// ---------------------------------------------------------------------------------------------

class Writer {
 public:
  Writer(const Grid& g, uint64_t seed, bool defects) : g_(g), shape_(g, seed), plan_(g, seed, defects) {}
  const Plan& plan() const { return plan_; }

  void write(Output& out, const std::string& comment) {
    std::string h = "ply\nformat binary_little_endian 1.0\ncomment " + comment + "\n";
    h += "element vertex " + std::to_string(plan_.vertex_count()) + "\n";
    h += "property float x\nproperty float y\nproperty float z\n";
    h += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
    h += "element face " + std::to_string(plan_.face_count()) + "\n";
    h += "property list uchar int vertex_indices\nend_header\n";
    out.bytes(h.data(), h.size());
    ring_vertices(out);
    side_vertices(out, false);
    side_vertices(out, true);
    extra_vertices(out);
    if (out.vertices() != plan_.vertex_count()) throw std::logic_error("gen_scan: vertex count mismatch");
    for (uint32_t r = 0; r < g_.V; ++r) quad_row(out, r);
    side_faces(out, false);
    side_faces(out, true);
    if (out.faces() != plan_.face_count()) throw std::logic_error("gen_scan: face count mismatch");
  }

 private:
  // Vertex k of the ring the shape is set to; o0 oc n0 nc: its faces' corners.
  Sample ring_sample(const Sherd& shape, uint32_t k, const Sample& o0, const Sample& oc, const Sample& n0,
                     const Sample& nc) const {
    const uint32_t C = g_.C, T = g_.T;
    if (k == 0) return o0;
    if (k < C) return shape.outer(k);
    if (k == C) return oc;
    if (k < C + T) return shape.rim(oc, nc, k - C);
    if (k == C + T) return nc;
    if (k < 2 * C + T) return shape.inner(g_.inner_k(k));
    if (k == 2 * C + T) return n0;
    return shape.bottom(o0, n0, g_.L - k);
  }

  // The rings, in blocks: the two cores compute one half-block each, then both are written in
  // order (about 2 MB a block, so memory stays flat).
  void ring_vertices(Output& out) {
    const uint32_t per_half = std::max<uint32_t>(1, (1u << 20) / (16 * g_.L));
    std::vector<char> first, second;
    Sherd other = shape_;
    for (uint32_t r0 = 0; r0 <= g_.V; r0 += 2 * per_half) {
      const uint32_t mid = std::min(g_.V + 1, r0 + per_half), end = std::min(g_.V + 1, mid + per_half);
      std::exception_ptr failed;
      std::thread worker([&] {
        try {
          ring_records(other, mid, end, second);
        } catch (...) {
          failed = std::current_exception();
        }
      });
      try {
        ring_records(shape_, r0, mid, first);
      } catch (...) {
        worker.join();
        throw;
      }
      worker.join();
      if (failed) std::rethrow_exception(failed);
      out.vertex_records(first);
      out.vertex_records(second);
    }
  }

  // Records of rings [r0, r1) into recs (cleared first). Blocks touch disjoint defect fields.
  void ring_records(Sherd& shape, uint32_t r0, uint32_t r1, std::vector<char>& recs) {
    recs.clear();
    const auto& touches = plan_.vertex_touches();
    std::size_t next_touch = static_cast<std::size_t>(
        std::lower_bound(touches.begin(), touches.end(), r0, [](const VertexTouch& t, uint32_t r) { return t.r < r; }) -
        touches.begin());
    float xyz[3];
    uint8_t rgba[4];
    const auto put = [&] {
      char rec[16];
      std::memcpy(rec, xyz, 12);
      std::memcpy(rec + 12, rgba, 4);
      recs.insert(recs.end(), rec, rec + 16);
    };
    for (uint32_t r = r0; r < r1; ++r) {
      shape.set_ring(r);
      const Sample o0 = shape.outer(0), oc = shape.outer(g_.C), n0 = shape.inner(0), nc = shape.inner(g_.C);
      const std::vector<Run>& gone = plan_.removed(r);
      std::size_t next_gone = 0;
      for (uint32_t k = 0; k < g_.L; ++k) {
        if (next_gone < gone.size() && k == gone[next_gone].lo) {
          k = gone[next_gone++].hi - 1;
          continue;
        }
        Sample s = ring_sample(shape, k, o0, oc, n0, nc);
        if (!(next_touch < touches.size() && touches[next_touch].r == r && touches[next_touch].k == k)) {
          to_record(s, xyz, rgba);
          put();
          continue;
        }
        // A site vertex carries one touch only (sites share no vertex).
        const VertexTouch& t = touches[next_touch++];
        Defect& d = plan_.defects()[t.defect];
        if (t.role == Role::spike) s.p = s.p + s.n * (d.outer ? -kSpikeMm : kSpikeMm);
        to_record(s, xyz, rgba);
        if (t.role == Role::snap_a || t.role == Role::snap_b)
          for (float& x : xyz) x = snap(x);
        if (t.role == Role::copy_source || t.role == Role::snap_a) {
          std::memcpy(d.a, xyz, sizeof xyz);
          std::memcpy(d.rgba, rgba, sizeof rgba);
        }
        if (t.role == Role::snap_b) std::memcpy(d.b, xyz, sizeof xyz);
        put();
      }
    }
  }

  void side_vertices(Output& out, bool right_end) {
    const uint32_t r = right_end ? g_.V : 0;
    shape_.set_ring(r);
    const Sample o0 = shape_.outer(0), oc = shape_.outer(g_.C), n0 = shape_.inner(0), nc = shape_.inner(g_.C);
    std::vector<Sample> ring(g_.L);
    for (uint32_t k = 0; k < g_.L; ++k) ring[k] = ring_sample(shape_, k, o0, oc, n0, nc);
    float xyz[3];
    uint8_t rgba[4];
    for (uint32_t j = 1; j < g_.T; ++j) {
      for (uint32_t i = 1; i < g_.C; ++i) {
        to_record(shape_.side(ring, right_end, i, j), xyz, rgba);
        out.vertex(xyz, rgba);
      }
    }
  }

  void extra_vertices(Output& out) {
    for (const Defect& d : plan_.defects()) {
      if (d.kind == Kind::duplicate_vertex) out.vertex(d.a, d.rgba);
      if (d.kind == Kind::zero_area) {
        float m[3];
        for (int c = 0; c < 3; ++c) m[c] = static_cast<float>((static_cast<double>(d.a[c]) + d.b[c]) * 0.5);
        out.vertex(m, d.rgba);
      }
    }
  }

  void quad_row(Output& out, uint32_t r) {
    const uint32_t L = g_.L;
    const auto& touches = plan_.quad_touches();
    const bool touched_row = next_quad_ < touches.size() && touches[next_quad_].r == r;
    if (plan_.cut(r).empty() && plan_.removed(r).empty() && plan_.removed(r + 1).empty() && !touched_row) {
      const uint32_t lo = plan_.ring_start(r), hi = plan_.ring_start(r + 1);
      for (uint32_t k = 0; k < L; ++k) {
        const uint32_t kn = k + 1 == L ? 0 : k + 1;
        const auto two = split(((r + k) & 1u) == 0, lo + k, hi + k, hi + kn, lo + kn);
        out.face(two[0][0], two[0][1], two[0][2]);
        out.face(two[1][0], two[1][1], two[1][2]);
      }
      return;
    }
    for (uint32_t k = 0; k < L; ++k) {
      if (plan_.is_cut(r, k)) continue;
      const uint32_t kn = k + 1 == L ? 0 : k + 1;
      const uint32_t a = plan_.index(r, k), b = plan_.index(r + 1, k);
      const uint32_t c = plan_.index(r + 1, kn), d = plan_.index(r, kn);
      const bool even = ((r + k) & 1u) == 0;
      auto two = split(even, a, b, c, d);
      if (!(next_quad_ < touches.size() && touches[next_quad_].r == r && touches[next_quad_].k == k)) {
        out.face(two[0][0], two[0][1], two[0][2]);
        out.face(two[1][0], two[1][1], two[1][2]);
        continue;
      }
      const Defect& site = plan_.defects()[touches[next_quad_++].defect];
      switch (site.kind) {
        case Kind::duplicate_vertex:  // this quad's faces at a use the copy
          for (Tri& t : two)
            for (uint32_t& v : t)
              if (v == a) v = site.extra;
          out.face(two[0][0], two[0][1], two[0][2]);
          out.face(two[1][0], two[1][1], two[1][2]);
          break;
        case Kind::zero_area: {  // (a, b, x) -> (a, m, x) + (m, b, x), and (a, b, m) closes the T
          const uint32_t m = site.extra, x = two[0][2];
          out.face(a, m, x);
          out.face(m, b, x);
          out.face(a, b, m);
          out.face(two[1][0], two[1][1], two[1][2]);
          break;
        }
        case Kind::repeated_index:
          out.face(two[0][0], two[0][1], two[0][2]);
          out.face(two[1][0], two[1][1], two[1][2]);
          out.face(a, a, b);
          break;
        case Kind::duplicate_face:
          out.face(two[0][0], two[0][1], two[0][2]);
          out.face(two[0][0], two[0][1], two[0][2]);
          out.face(two[1][0], two[1][1], two[1][2]);
          break;
        case Kind::flipped:
          out.face(two[0][0], two[0][2], two[0][1]);
          out.face(two[1][0], two[1][1], two[1][2]);
          break;
        case Kind::spike:
          break;
      }
    }
  }

  void side_faces(Output& out, bool right_end) {
    for (uint32_t j = 0; j < g_.T; ++j) {
      for (uint32_t i = 0; i < g_.C; ++i) {
        const uint32_t p00 = plan_.side(right_end, i, j), p10 = plan_.side(right_end, i + 1, j);
        const uint32_t p11 = plan_.side(right_end, i + 1, j + 1), p01 = plan_.side(right_end, i, j + 1);
        // Counter-clockwise seen from outside: up the face then across the wall faces -e_theta.
        const bool even = ((i + j) & 1u) == 0;
        const auto two = right_end ? split(even, p00, p01, p11, p10) : split(even, p00, p10, p11, p01);
        out.face(two[0][0], two[0][1], two[0][2]);
        out.face(two[1][0], two[1][1], two[1][2]);
      }
    }
  }

  Grid g_;
  Sherd shape_;
  Plan plan_;
  std::size_t next_quad_ = 0;
};

}  // namespace

StreamedSherdSummary write_streamed_sherd(const std::string& path, const StreamedSherdOptions& options) {
  const uint64_t faces = options.faces;
  if (faces < kStreamedSherdMinFaces || faces > kStreamedSherdMaxFaces)
    throw std::invalid_argument("--faces must be from " + std::to_string(kStreamedSherdMinFaces) + " to " +
                                std::to_string(kStreamedSherdMaxFaces));
  const Grid g = grid_for(faces);
  Writer writer(g, options.seed, options.defects);
  const Plan& plan = writer.plan();
  const std::string tmp = path + ".tmp";
  StreamedSherdSummary summary;
  try {
    Output out(tmp);
    writer.write(out, "gen_scan faces " + std::to_string(faces) + " seed " + std::to_string(options.seed) +
                          (options.defects ? " defects" : ""));
    out.close();
    std::filesystem::rename(tmp, path);
    summary.vertices = out.vertices();
    summary.faces = out.faces();
    summary.bytes = out.written();
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  summary.rings = g.V + 1;
  summary.ring_vertices = g.L;
  summary.face_quads = g.C;
  summary.wall_quads = g.T;
  summary.cell_across = g.hs;
  summary.cell_up = g.hz;
  summary.holes = plan.holes().size();
  summary.cut_quads = plan.cut_quads();
  summary.removed_vertices = plan.removed_vertices();
  if (options.defects)
    for (int k = 0; k < kKinds; ++k) summary.defects.emplace_back(kKindNames[k], plan.kind_count(static_cast<Kind>(k)));
  return summary;
}

}  // namespace gravifix::sample
