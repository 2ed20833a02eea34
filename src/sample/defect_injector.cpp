// The defect injector: site selection, one builder per defect kind, and the expected effect of each.
#include "defect_injector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "mesh/closest_point.hpp"
#include "mesh/vec3.hpp"
#include "random.hpp"

namespace gravifix::inject {

namespace {

using sample::Rng;
using sample::splitmix64;

/// x rounded to float and back. Out of line on purpose: GCC 12.2's SLP vectorizer at -O2 drops
/// the round trip when two of these sit side by side (x and y of a point), leaving x unrounded.
[[gnu::noinline]] double float_round(double x) { return static_cast<double>(static_cast<float>(x)); }
bool is_float(double x) { return float_round(x) == x; }

/// (a + b) / 2 when it is exact (so the three points are exactly collinear) and, for a float mesh
/// whose a and b are floats, representable as float too; otherwise false.
bool exact_midpoint(double a, double b, bool float_coords, double& m) {
  const double s = a + b;
  if (!std::isfinite(s)) return false;
  const double bb = s - a, aa = s - bb;
  if ((a - aa) + (b - bb) != 0) return false;  // two-sum error: the sum was rounded
  m = s * 0.5;
  if (m * 2.0 != s) return false;  // underflow
  if (float_coords && is_float(a) && is_float(b) && !is_float(m)) return false;
  return true;
}

// A site: a regular vertex with a flat neighbourhood, and its CCW fan.
struct Site {
  uint32_t v = 0;
  Vec3 p, n;                      // position, unit normal (area-weighted)
  double h = 0;                 // mean length of its edges
  std::vector<uint32_t> ring;   // neighbours, counter-clockwise about n
  std::vector<uint32_t> fan;    // fan[j] = face (v, ring[j], ring[j+1])
};

// A disk of faces around a site, with its boundary.
struct Patch {
  std::vector<uint32_t> faces;     // original indices, sorted
  std::vector<uint32_t> vertices;  // sorted
  std::vector<uint32_t> interior;  // vertices all of whose faces are in the patch, sorted
  int64_t boundary_edges = 0;
  bool two_ring = false;           // faces around the site and its neighbours (else its fan only)
};

constexpr std::array<DefectKind, kDefectKindCount> kAllKinds = {
    DefectKind::crack,           DefectKind::duplicate_face,    DefectKind::zero_area_face,
    DefectKind::repeated_index_face, DefectKind::piercing_triangle, DefectKind::fin,
    DefectKind::bow_tie,         DefectKind::floating_island,   DefectKind::overlapping_layer,
    DefectKind::flipped_patch,   DefectKind::nan_vertex,        DefectKind::out_of_range_index,
    DefectKind::native_hole,
};

class Injector {
 public:
  Injector(IndexedMesh& mesh, const InjectionOptions& opt)
      : m_(mesh), opt_(opt), order_rng_(0), rng_(0) {
    uint64_t s = opt.seed;
    order_rng_ = Rng(splitmix64(s));
    rng_ = Rng(splitmix64(s));
  }

  InjectionReport run();

 private:
  // --- the original mesh ------------------------------------------------------------------
  Vec3 pos(uint32_t v) const {
    const double* q = &m_.positions[3 * static_cast<std::size_t>(v)];
    return {q[0], q[1], q[2]};
  }
  const uint32_t* tri(uint32_t f) const { return &m_.triangles[3 * static_cast<std::size_t>(f)]; }
  void build_topology();
  bool fan_of(uint32_t u, std::vector<uint32_t>* ring, std::vector<uint32_t>* faces) const;
  bool regular(uint32_t u);
  bool examine(uint32_t v, Site& s);
  bool spaced(uint32_t v) const;
  void block_around(uint32_t v);
  Patch disk_patch(const Site& s);
  bool patch_is_disk(Patch& p) const;
  bool pick_site(DefectKind kind, uint32_t instance, InjectedDefect& d);

  // --- changes -----------------------------------------------------------------------------
  double store(double x) const {
    return m_.double_precision || !std::isfinite(x) ? x : float_round(x);
  }
  uint32_t add_vertex(Vec3 p, uint32_t like, InjectedDefect& d, bool exact = false);
  uint32_t add_face(uint32_t a, uint32_t b, uint32_t c, InjectedDefect& d);
  void set_face(uint32_t f, uint32_t a, uint32_t b, uint32_t c, InjectedDefect& d);
  void remove_face(uint32_t f, InjectedDefect& d);
  void frame(const Site& s, Vec3& t1, Vec3& t2);
  void finish_defect(InjectedDefect& d);
  void finalize(InjectionReport& r);

  // --- the kinds: false when the site does not suit the kind (nothing changed then) ----------
  bool build(DefectKind kind, uint32_t instance, const Site& s, InjectedDefect& d);
  bool crack(const Site& s, InjectedDefect& d);
  bool zero_area(const Site& s, InjectedDefect& d);
  bool add_duplicate_face(uint32_t instance, const Site& s, InjectedDefect& d);
  bool add_repeated_index_face(const Site& s, InjectedDefect& d);
  bool add_piercing_triangle(const Site& s, InjectedDefect& d);
  bool add_fin(const Site& s, InjectedDefect& d);
  bool add_bow_tie(const Site& s, InjectedDefect& d);
  bool add_floating_island(const Site& s, InjectedDefect& d);
  bool add_overlapping_layer(const Site& s, InjectedDefect& d);
  bool add_flipped_patch(const Site& s, InjectedDefect& d);
  bool add_nan_vertex(const Site& s, InjectedDefect& d);
  bool add_out_of_range_index(uint32_t instance, const Site& s, InjectedDefect& d);
  bool add_native_hole(const Site& s, InjectedDefect& d);

  IndexedMesh& m_;
  const InjectionOptions& opt_;
  Rng order_rng_, rng_;
  std::size_t nv0_ = 0, nf0_ = 0;
  bool colors_ = false, quality_ = false, flags_ = false;
  double mean_edge_ = 0, spacing_ = 0;

  std::vector<std::size_t> vf_off_;  // vertex -> incident faces (faces with 3 distinct in-range indices)
  std::vector<uint32_t> vf_;
  std::vector<int8_t> reg_;          // -1 unknown, 0 irregular, 1 regular
  std::vector<uint8_t> blocked_;
  std::vector<uint32_t> stamp_;      // BFS visit marks
  uint32_t epoch_ = 0;
  std::vector<uint32_t> perm_;       // lazily shuffled candidate order
  std::size_t cursor_ = 0;
  std::vector<Site> deferred_;       // good sites a kind could not use

  std::vector<Vec3> centers_;
  std::vector<uint8_t> face_removed_, vertex_removed_;
  struct BadIndex {
    uint32_t face;
    uint32_t variant;
  };
  std::vector<BadIndex> bad_;
  struct InputBad {  // an out-of-range index of the input: stays that far past the end
    uint32_t face;
    uint8_t corner;
    uint32_t excess;
  };
  std::vector<InputBad> input_bad_;
  std::vector<InjectedDefect> defects_;
  std::vector<uint32_t> footprint_;  // original vertices a defect lies at without using them
};

constexpr uint32_t kPlaceholder = UINT32_MAX;  // the out-of-range corner until finalize

void Injector::build_topology() {
  nv0_ = m_.vertex_count();
  nf0_ = m_.face_count();
  colors_ = m_.colors.size() == 4 * nv0_ && nv0_ > 0;
  quality_ = m_.quality.size() == nv0_ && nv0_ > 0;
  flags_ = m_.face_flags.size() == nf0_ && nf0_ > 0;
  reg_.assign(nv0_, -1);
  std::vector<uint32_t> deg(nv0_ + 1, 0);
  double edge_sum = 0;
  std::size_t edge_n = 0;
  for (uint32_t f = 0; f < nf0_; ++f) {
    const uint32_t* t = tri(f);
    const bool in_range = t[0] < nv0_ && t[1] < nv0_ && t[2] < nv0_;
    const bool valid = in_range && t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    if (!valid) {
      for (int k = 0; k < 3; ++k) {
        if (t[k] < nv0_) reg_[t[k]] = 0;
        else input_bad_.push_back({f, static_cast<uint8_t>(k), t[k] - static_cast<uint32_t>(nv0_)});
      }
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      ++deg[t[k]];
      const double len = norm(pos(t[k]) - pos(t[(k + 1) % 3]));
      if (std::isfinite(len)) edge_sum += len, ++edge_n;
    }
  }
  mean_edge_ = edge_n ? edge_sum / static_cast<double>(edge_n) : 0;
  vf_off_.assign(nv0_ + 1, 0);
  for (std::size_t v = 0; v < nv0_; ++v) vf_off_[v + 1] = vf_off_[v] + deg[v];
  vf_.resize(vf_off_[nv0_]);
  std::vector<std::size_t> fill(vf_off_.begin(), vf_off_.end() - 1);
  for (uint32_t f = 0; f < nf0_; ++f) {
    const uint32_t* t = tri(f);
    if (!(t[0] < nv0_ && t[1] < nv0_ && t[2] < nv0_) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    for (int k = 0; k < 3; ++k) vf_[fill[t[k]]++] = f;
  }
  blocked_.assign(nv0_, 0);
  stamp_.assign(nv0_, 0);
  face_removed_.assign(nf0_, 0);
  vertex_removed_.assign(nv0_, 0);
}

// The faces around u as one closed, consistently oriented fan: every edge (u, x) has exactly two
// faces, one traversing it each way. Ring and faces come out counter-clockwise.
bool Injector::fan_of(uint32_t u, std::vector<uint32_t>* ring, std::vector<uint32_t>* faces) const {
  const std::size_t b = vf_off_[u], e = vf_off_[u + 1], deg = e - b;
  if (deg < 3) return false;
  uint32_t from[64], to[64];
  if (deg > 64) return false;
  for (std::size_t j = 0; j < deg; ++j) {
    const uint32_t* t = tri(vf_[b + j]);
    const int k = t[0] == u ? 0 : t[1] == u ? 1 : 2;
    from[j] = t[(k + 1) % 3];
    to[j] = t[(k + 2) % 3];
  }
  for (std::size_t i = 0; i < deg; ++i)
    for (std::size_t j = i + 1; j < deg; ++j)
      if (from[i] == from[j] || to[i] == to[j]) return false;
  if (ring) ring->clear();
  if (faces) faces->clear();
  std::size_t j = 0, steps = 0;
  do {
    if (ring) ring->push_back(from[j]);
    if (faces) faces->push_back(vf_[b + j]);
    ++steps;
    std::size_t next = deg;
    for (std::size_t i = 0; i < deg; ++i)
      if (from[i] == to[j]) next = i;
    if (next == deg) return false;  // (u, to[j]) has no face the other way
    j = next;
  } while (j != 0 && steps <= deg);
  return steps == deg;
}

bool Injector::regular(uint32_t u) {
  if (reg_[u] < 0) reg_[u] = is_finite(pos(u)) && fan_of(u, nullptr, nullptr) ? 1 : 0;
  return reg_[u] == 1;
}

bool Injector::spaced(uint32_t v) const {
  if (blocked_[v]) return false;
  const Vec3 p = pos(v);
  for (const Vec3& c : centers_)
    if (norm(p - c) < spacing_) return false;
  return true;
}

void Injector::block_around(uint32_t v) {
  ++epoch_;
  std::vector<std::pair<uint32_t, uint32_t>> queue{{v, 0}};
  stamp_[v] = epoch_;
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const auto [u, level] = queue[q];
    blocked_[u] = 1;
    if (level >= opt_.block_hops) continue;
    for (std::size_t i = vf_off_[u]; i < vf_off_[u + 1]; ++i) {
      const uint32_t* t = tri(vf_[i]);
      for (int k = 0; k < 3; ++k)
        if (t[k] < nv0_ && stamp_[t[k]] != epoch_) {
          stamp_[t[k]] = epoch_;
          queue.push_back({t[k], level + 1});
        }
    }
  }
}

// Regular ball, flatness, frame. Only reads the original mesh (sites are far from every change).
bool Injector::examine(uint32_t v, Site& s) {
  if (!regular(v)) return false;
  ++epoch_;
  std::vector<std::pair<uint32_t, uint32_t>> ball{{v, 0}};
  stamp_[v] = epoch_;
  std::vector<uint32_t> ring;
  const uint32_t radius = std::max<uint32_t>(opt_.min_hops_from_irregular, 2);
  for (std::size_t q = 0; q < ball.size(); ++q) {
    const auto [u, level] = ball[q];
    if (!regular(u)) return false;
    if (level >= radius) continue;
    fan_of(u, &ring, nullptr);
    for (uint32_t w : ring)
      if (stamp_[w] != epoch_) {
        stamp_[w] = epoch_;
        ball.push_back({w, level + 1});
      }
  }
  s = Site{};
  s.v = v;
  s.p = pos(v);
  fan_of(v, &s.ring, &s.fan);
  Vec3 n;
  double h = 0;
  for (std::size_t j = 0; j < s.ring.size(); ++j) {
    const Vec3 a = pos(s.ring[j]), b = pos(s.ring[(j + 1) % s.ring.size()]);
    n = n + cross(a - s.p, b - s.p);
    h += norm(a - s.p);
  }
  s.h = h / static_cast<double>(s.ring.size());
  if (!(norm(n) > 0) || !(s.h > 0)) return false;
  s.n = normalized(n);
  const double min_cos = std::cos(opt_.max_tilt_degrees * std::numbers::pi / 180.0);
  for (const auto& [u, level] : ball) {
    if (level > 2) break;  // BFS order: levels are non-decreasing
    for (std::size_t i = vf_off_[u]; i < vf_off_[u + 1]; ++i) {
      const uint32_t* t = tri(vf_[i]);
      const Vec3 fn = cross(pos(t[1]) - pos(t[0]), pos(t[2]) - pos(t[0]));
      const double len = norm(fn);
      if (!(len > 1e-12 * s.h * s.h)) return false;
      if (dot(fn, s.n) < min_cos * len) return false;
    }
  }
  return true;
}

bool Injector::patch_is_disk(Patch& p) const {
  std::vector<std::pair<uint64_t, int>> edges;  // undirected key, face count
  std::vector<uint64_t> keys;
  for (uint32_t f : p.faces) {
    const uint32_t* t = tri(f);
    for (int k = 0; k < 3; ++k) {
      uint64_t a = t[k], b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      keys.push_back((a << 32) | b);
    }
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint64_t> boundary;
  std::size_t edge_count = 0;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    ++edge_count;
    if (j - i == 1) boundary.push_back(keys[i]);
    if (j - i > 2) return false;
    i = j;
  }
  p.vertices.clear();
  for (uint32_t f : p.faces)
    for (int k = 0; k < 3; ++k) p.vertices.push_back(tri(f)[k]);
  std::sort(p.vertices.begin(), p.vertices.end());
  p.vertices.erase(std::unique(p.vertices.begin(), p.vertices.end()), p.vertices.end());
  const int64_t chi = static_cast<int64_t>(p.vertices.size()) - static_cast<int64_t>(edge_count) +
                      static_cast<int64_t>(p.faces.size());
  if (chi != 1 || boundary.size() < 3) return false;
  // One simple loop: every boundary vertex has two boundary edges, and walking covers them all.
  std::vector<uint32_t> bv;
  for (uint64_t k : boundary) bv.push_back(static_cast<uint32_t>(k >> 32)), bv.push_back(static_cast<uint32_t>(k));
  std::sort(bv.begin(), bv.end());
  for (std::size_t i = 0; i < bv.size(); i += 2)
    if (i + 1 >= bv.size() || bv[i] != bv[i + 1] || (i + 2 < bv.size() && bv[i + 2] == bv[i])) return false;
  {
    std::vector<uint8_t> used(boundary.size(), 0);
    uint32_t start = static_cast<uint32_t>(boundary[0] >> 32), cur = static_cast<uint32_t>(boundary[0]);
    used[0] = 1;
    std::size_t walked = 1;
    while (cur != start) {
      bool moved = false;
      for (std::size_t i = 0; i < boundary.size() && !moved; ++i) {
        if (used[i]) continue;
        const uint32_t a = static_cast<uint32_t>(boundary[i] >> 32), b = static_cast<uint32_t>(boundary[i]);
        if (a == cur || b == cur) {
          used[i] = 1;
          cur = a == cur ? b : a;
          ++walked;
          moved = true;
        }
      }
      if (!moved) return false;
    }
    if (walked != boundary.size()) return false;
  }
  p.boundary_edges = static_cast<int64_t>(boundary.size());
  p.interior.clear();
  for (uint32_t v : p.vertices) {
    if (std::binary_search(bv.begin(), bv.end(), v)) continue;
    bool all = true;
    for (std::size_t i = vf_off_[v]; i < vf_off_[v + 1] && all; ++i)
      all = std::binary_search(p.faces.begin(), p.faces.end(), vf_[i]);
    if (!all) return false;
    p.interior.push_back(v);
  }
  return true;
}

// The faces around the site and its neighbours when they form a disk with one simple boundary
// loop, else the site's fan (always a disk for a regular vertex).
Patch Injector::disk_patch(const Site& s) {
  Patch p;
  p.two_ring = true;
  std::vector<uint32_t> centre = s.ring;
  centre.push_back(s.v);
  for (uint32_t u : centre)
    for (std::size_t i = vf_off_[u]; i < vf_off_[u + 1]; ++i) p.faces.push_back(vf_[i]);
  std::sort(p.faces.begin(), p.faces.end());
  p.faces.erase(std::unique(p.faces.begin(), p.faces.end()), p.faces.end());
  if (patch_is_disk(p)) return p;
  p = Patch{};
  p.faces = s.fan;
  std::sort(p.faces.begin(), p.faces.end());
  patch_is_disk(p);
  return p;
}

// `exact`: p is stored as given (a copy of a vertex), else rounded to float for a float mesh.
uint32_t Injector::add_vertex(Vec3 p, uint32_t like, InjectedDefect& d, bool exact) {
  const auto v = static_cast<uint32_t>(m_.vertex_count());
  if (exact) m_.positions.insert(m_.positions.end(), {p.x, p.y, p.z});
  else m_.positions.insert(m_.positions.end(), {store(p.x), store(p.y), store(p.z)});
  if (colors_)
    for (int c = 0; c < 4; ++c) m_.colors.push_back(m_.colors[4 * static_cast<std::size_t>(like) + c]);
  if (quality_) m_.quality.push_back(m_.quality[like]);
  d.added_vertices.push_back(v);
  return v;
}

uint32_t Injector::add_face(uint32_t a, uint32_t b, uint32_t c, InjectedDefect& d) {
  const auto f = static_cast<uint32_t>(m_.face_count());
  m_.triangles.insert(m_.triangles.end(), {a, b, c});
  if (flags_) m_.face_flags.push_back(0);
  d.added_faces.push_back(f);
  return f;
}

void Injector::set_face(uint32_t f, uint32_t a, uint32_t b, uint32_t c, InjectedDefect& d) {
  uint32_t* t = &m_.triangles[3 * static_cast<std::size_t>(f)];
  t[0] = a, t[1] = b, t[2] = c;
  if (std::find(d.changed_faces.begin(), d.changed_faces.end(), f) == d.changed_faces.end())
    d.changed_faces.push_back(f);
}

void Injector::remove_face(uint32_t f, InjectedDefect& d) {
  face_removed_[f] = 1;
  d.removed_faces.push_back(f);
}

// A random unit tangent t1 and t2 = n x t1.
void Injector::frame(const Site& s, Vec3& t1, Vec3& t2) {
  const Vec3 r = pos(s.ring[0]) - s.p;
  const Vec3 e1 = normalized(r - s.n * dot(r, s.n)), e2 = cross(s.n, e1);
  const double angle = rng_.uniform(0.0, 2.0 * std::numbers::pi);
  t1 = e1 * std::cos(angle) + e2 * std::sin(angle);
  t1 = normalized(t1 - s.n * dot(t1, s.n));
  t2 = cross(s.n, t1);
}

bool Injector::crack(const Site& s, InjectedDefect& d) {
  Vec3 t1, t2;
  frame(s, t1, t2);
  // Path p0 p1 [p2 = site] p3 p4, walking along +t1 and -t1, without chords.
  auto ring_of = [&](uint32_t u) {
    std::vector<uint32_t> r;
    fan_of(u, &r, nullptr);
    return r;
  };
  auto best_step = [&](uint32_t from, Vec3 dir, const std::vector<uint32_t>& avoid) -> uint32_t {
    uint32_t best = kPlaceholder;
    double best_cos = 0.3;  // must make progress along dir
    for (uint32_t w : ring_of(from)) {
      if (std::find(avoid.begin(), avoid.end(), w) != avoid.end()) continue;
      const Vec3 e = pos(w) - pos(from);
      const double c = dot(e, dir) / norm(e);
      if (c > best_cos) best_cos = c, best = w;
    }
    return best;
  };
  std::array<uint32_t, 5> path{};
  path[2] = s.v;
  path[3] = best_step(s.v, t1, {});
  if (path[3] == kPlaceholder) return false;
  std::vector<uint32_t> avoid = ring_of(s.v);
  avoid.push_back(s.v);
  path[4] = best_step(path[3], t1, avoid);
  std::vector<uint32_t> avoid1 = ring_of(path[3]);
  avoid1.push_back(path[3]);
  path[1] = best_step(s.v, t1 * -1.0, avoid1);
  if (path[4] == kPlaceholder || path[1] == kPlaceholder) return false;
  std::vector<uint32_t> avoid0 = avoid;
  for (uint32_t w : {path[3], path[4]}) {
    const auto r = ring_of(w);
    avoid0.insert(avoid0.end(), r.begin(), r.end());
    avoid0.push_back(w);
  }
  path[0] = best_step(path[1], t1 * -1.0, avoid0);
  if (path[0] == kPlaceholder) return false;
  for (int i = 0; i < 5; ++i) {
    const auto r = ring_of(path[i]);
    for (int j = i + 2; j < 5; ++j)
      if (path[j] == path[i] || std::find(r.begin(), r.end(), path[j]) != r.end()) return false;
  }
  // Duplicate p1..p3; the faces on one side (counter-clockwise from p[i+1] to p[i-1]) take the
  // copies. Both faces of a path edge are found from each end alike, so the sides agree.
  std::array<std::vector<uint32_t>, 5> side;
  for (int i = 1; i <= 3; ++i) {  // all fans first: the changes below would break them
    std::vector<uint32_t> ring, faces;
    fan_of(path[i], &ring, &faces);
    const auto k = ring.size();
    const auto out = static_cast<std::size_t>(std::find(ring.begin(), ring.end(), path[i + 1]) - ring.begin());
    const auto in = static_cast<std::size_t>(std::find(ring.begin(), ring.end(), path[i - 1]) - ring.begin());
    for (std::size_t j = out; j != in; j = (j + 1) % k) side[i].push_back(faces[j]);
  }
  for (int i = 1; i <= 3; ++i) {
    const uint32_t copy = add_vertex(pos(path[i]), path[i], d, /*exact=*/true);
    for (const uint32_t f : side[i]) {
      uint32_t t[3] = {tri(f)[0], tri(f)[1], tri(f)[2]};
      for (uint32_t& x : t)
        if (x == path[i]) x = copy;
      set_face(f, t[0], t[1], t[2], d);
    }
  }
  d.description = "crack: a path of 5 vertices (4 edges) through the site; its 3 inner vertices duplicated "
                  "(identical coordinates) and the faces on one side (" + std::to_string(d.changed_faces.size()) +
                  ") re-pointed to the copies: a zero-width slit, one boundary loop of 8 edges";
  ExpectedEffect& e = d.effect;
  e.vertices = 3;
  e.duplicate_vertices = 3;
  e.boundary_edges = 8;
  e.boundary_loops = 1;
  e.euler_characteristic = -1;
  return true;
}

bool Injector::zero_area(const Site& s, InjectedDefect& d) {
  // An edge (a, b) of the site's fan whose midpoint m is exact: face (a, b, c) becomes (a, m, c) and
  // (m, b, c), and the zero-area face (a, b, m) closes the sliver against the unsplit face across.
  const std::size_t k = s.fan.size();
  const std::size_t start = rng_.below(k);
  for (std::size_t jj = 0; jj < k; ++jj) {
    const uint32_t f = s.fan[(start + jj) % k];
    const uint32_t* t = tri(f);
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = t[e], b = t[(e + 1) % 3], c = t[(e + 2) % 3];
      const Vec3 pa = pos(a), pb = pos(b);
      Vec3 mid;
      const bool fl = !m_.double_precision;
      if (!exact_midpoint(pa.x, pb.x, fl, mid.x) || !exact_midpoint(pa.y, pb.y, fl, mid.y) ||
          !exact_midpoint(pa.z, pb.z, fl, mid.z))
        continue;
      const uint32_t mv = add_vertex(mid, a, d, /*exact=*/true);
      set_face(f, a, mv, c, d);
      add_face(mv, b, c, d);
      add_face(a, b, mv, d);
      d.variant = 0;
      d.description = "zero_area_face: edge (" + std::to_string(a) + ", " + std::to_string(b) +
                      ") split at its exact midpoint on one side only; the last added face (a, b, m) has "
                      "three distinct, exactly collinear corners and keeps the surface closed";
      d.effect.vertices = 1;
      d.effect.faces = 2;
      d.effect.degenerate_faces = 1;
      return true;
    }
  }
  return false;
}

// The defect of `kind` at site s (each kind's comment in defect_injector.hpp).
bool Injector::build(DefectKind kind, uint32_t instance, const Site& s, InjectedDefect& d) {
  switch (kind) {
    case DefectKind::crack:
      return crack(s, d);
    case DefectKind::zero_area_face:
      return zero_area(s, d);
    case DefectKind::duplicate_face:
      return add_duplicate_face(instance, s, d);
    case DefectKind::repeated_index_face:
      return add_repeated_index_face(s, d);
    case DefectKind::piercing_triangle:
      return add_piercing_triangle(s, d);
    case DefectKind::fin:
      return add_fin(s, d);
    case DefectKind::bow_tie:
      return add_bow_tie(s, d);
    case DefectKind::floating_island:
      return add_floating_island(s, d);
    case DefectKind::overlapping_layer:
      return add_overlapping_layer(s, d);
    case DefectKind::flipped_patch:
      return add_flipped_patch(s, d);
    case DefectKind::nan_vertex:
      return add_nan_vertex(s, d);
    case DefectKind::out_of_range_index:
      return add_out_of_range_index(instance, s, d);
    case DefectKind::native_hole:
      return add_native_hole(s, d);
  }
  return false;
}

bool Injector::add_duplicate_face(uint32_t instance, const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const std::size_t k = s.ring.size();
  const uint32_t f = s.fan[rng_.below(k)];
  const uint32_t a = tri(f)[0], b = tri(f)[1], c = tri(f)[2];
  d.variant = instance % 2;
  if (d.variant == 0) add_face(a, b, c, d);
  else add_face(a, c, b, d);
  d.description = std::string("duplicate_face: face ") + std::to_string(f) + " repeated with " +
                  (d.variant == 0 ? "the same winding" : "reversed winding") +
                  " (variant alternates by instance); its 3 edges get 3 faces each";
  e.faces = 1;
  e.duplicate_faces = 1;
  e.nonmanifold_edges = 3;
  e.euler_characteristic = 1;
  return true;
}

bool Injector::add_repeated_index_face(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const std::size_t k = s.ring.size();
  const uint32_t b = s.ring[rng_.below(k)];
  add_face(s.v, s.v, b, d);
  d.description = "repeated_index_face: face (v, v, w) on the site v and a neighbour w";
  e.faces = 1;
  e.degenerate_faces = 1;
  e.repeated_index_faces = 1;
  return true;
}

bool Injector::add_piercing_triangle(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const double h = s.h;
  const Vec3 P = s.p, N = s.n;
  Vec3 t1, t2;
  frame(s, t1, t2);
  const uint32_t p = add_vertex(P + t1 * (0.4 * h) + N * (0.5 * h), s.v, d);
  const uint32_t q = add_vertex(P + t1 * (0.4 * h) - N * (0.5 * h), s.v, d);
  add_face(s.v, p, q, d);
  d.description = "piercing_triangle: face (v, p, q) with p, q at 0.5 h above and below the surface, "
                  "0.4 h sideways of the site v: it cuts the site's faces along a segment from v";
  e.vertices = 2;
  e.faces = 1;
  e.boundary_edges = 3;
  e.boundary_loops = 1;
  e.nonmanifold_vertices = 1;
  e.intersecting_defects = 1;
  return true;
}

bool Injector::add_fin(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const std::size_t k = s.ring.size();
  const double h = s.h;
  const Vec3 P = s.p, N = s.n;
  const uint32_t b = s.ring[rng_.below(k)];
  const uint32_t apex = add_vertex((P + pos(b)) * 0.5 + N * (0.6 * h), s.v, d);
  add_face(s.v, b, apex, d);
  d.description = "fin: a third face (v, w, apex) on the interior edge (v, w), apex 0.6 h above the "
                  "edge's midpoint along the site normal";
  e.vertices = 1;
  e.faces = 1;
  e.nonmanifold_edges = 1;
  e.boundary_edges = 2;
  e.boundary_loops = 1;
  return true;
}

bool Injector::add_bow_tie(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const double h = s.h;
  const Vec3 P = s.p, N = s.n;
  Vec3 t1, t2;
  frame(s, t1, t2);
  uint32_t r[3];
  for (int i = 0; i < 3; ++i) {
    const double a = 2.0 * std::numbers::pi * i / 3.0;
    r[i] = add_vertex(P + N * (0.6 * h) + (t1 * std::cos(a) + t2 * std::sin(a)) * (0.3 * h), s.v, d);
  }
  for (int i = 0; i < 3; ++i) add_face(s.v, r[(i + 1) % 3], r[i], d);
  add_face(r[0], r[1], r[2], d);
  d.description = "bow_tie: a closed, outward-oriented tetrahedron (cone of 3 sides + cap) standing on "
                  "the site vertex only: base 0.6 h up the normal, radius 0.3 h";
  e.vertices = 3;
  e.faces = 4;
  e.nonmanifold_vertices = 1;
  e.euler_characteristic = 1;
  return true;
}

bool Injector::add_floating_island(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const double h = s.h;
  const Vec3 P = s.p, N = s.n;
  Vec3 t1, t2;
  frame(s, t1, t2);
  uint32_t g[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      g[i][j] = add_vertex(P + N * (0.5 * h) + t1 * (0.25 * h * (i - 1)) + t2 * (0.25 * h * (j - 1)), s.v, d);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      add_face(g[i][j], g[i + 1][j], g[i + 1][j + 1], d);
      add_face(g[i][j], g[i + 1][j + 1], g[i][j + 1], d);
    }
  d.description = "floating_island: a flat 3 x 3 vertex grid (8 faces, 0.5 h square) parallel to the "
                  "tangent plane, 0.5 h above the site, facing out; touches nothing";
  e.vertices = 9;
  e.faces = 8;
  e.shells = 1;
  e.boundary_edges = 8;
  e.boundary_loops = 1;
  e.euler_characteristic = 1;
  return true;
}

bool Injector::add_overlapping_layer(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const double h = s.h;
  const Vec3 N = s.n;
  const Patch patch = disk_patch(s);
  std::vector<uint32_t> copy(patch.vertices.size());
  const double offset = 0.02 * h;
  for (std::size_t i = 0; i < patch.vertices.size(); ++i)
    copy[i] = add_vertex(pos(patch.vertices[i]) + N * offset, patch.vertices[i], d);
  footprint_ = patch.vertices;
  auto copy_of = [&](uint32_t v) {
    return copy[static_cast<std::size_t>(std::lower_bound(patch.vertices.begin(), patch.vertices.end(), v) -
                                         patch.vertices.begin())];
  };
  for (uint32_t f : patch.faces) add_face(copy_of(tri(f)[0]), copy_of(tri(f)[1]), copy_of(tri(f)[2]), d);
  d.variant = patch.two_ring ? 1 : 0;
  d.description = "overlapping_layer: a copy of the " + std::to_string(patch.faces.size()) + " faces " +
                  (patch.two_ring ? "around the site and its neighbours" : "around the site") +
                  " (a disk), translated 0.02 h along the site normal (outwards): near-coincident, "
                  "separate shell, does not intersect the surface";
  e.vertices = static_cast<int64_t>(patch.vertices.size());
  e.faces = static_cast<int64_t>(patch.faces.size());
  e.shells = 1;
  e.boundary_edges = patch.boundary_edges;
  e.boundary_loops = 1;
  e.euler_characteristic = 1;
  return true;
}

bool Injector::add_flipped_patch(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const Patch patch = disk_patch(s);
  for (uint32_t f : patch.faces) {
    const uint32_t* t = tri(f);
    set_face(f, t[0], t[2], t[1], d);
  }
  d.variant = patch.two_ring ? 1 : 0;
  d.description = "flipped_patch: the winding of the " + std::to_string(patch.faces.size()) + " faces " +
                  (patch.two_ring ? "around the site and its neighbours" : "around the site") +
                  " (a disk) reversed; every edge on the disk's rim becomes inconsistent";
  e.inconsistent_edges = patch.boundary_edges;
  return true;
}

bool Injector::add_nan_vertex(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const std::size_t k = s.ring.size();
  const uint32_t f = s.fan[rng_.below(k)];
  const uint32_t a = tri(f)[0], b = tri(f)[1], c = tri(f)[2];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const uint32_t w = add_vertex({nan, nan, nan}, a, d);
  set_face(f, a, b, w, d);
  add_face(b, c, w, d);
  add_face(c, a, w, d);
  d.description = "nan_vertex: face " + std::to_string(f) +
                  " split 1-to-3 about a new vertex whose coordinates are all NaN (topology stays closed)";
  e.vertices = 1;
  e.faces = 2;
  e.invalid_vertices = 1;
  return true;
}

bool Injector::add_out_of_range_index(uint32_t instance, const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const std::size_t k = s.ring.size();
  const uint32_t b = s.ring[rng_.below(k)];
  d.variant = instance % 2;
  const uint32_t f = add_face(s.v, b, kPlaceholder, d);
  bad_.push_back({f, d.variant});
  d.description = std::string("out_of_range_index: face (v, w, bad) on the edge (v, w) with bad = ") +
                  (d.variant == 0 ? "the final vertex count (one past the end)"
                                  : "UINT32_MAX (a PLY index of -1)") +
                  " (variant alternates by instance); the PLY reader drops such faces, consumers of "
                  "the in-memory mesh must check";
  e.out_of_range_faces = 1;
  return true;
}

bool Injector::add_native_hole(const Site& s, InjectedDefect& d) {
  ExpectedEffect& e = d.effect;
  const Patch patch = disk_patch(s);
  for (uint32_t f : patch.faces) remove_face(f, d);
  if (opt_.remove_orphaned_vertices)
    for (uint32_t v : patch.interior) {
      vertex_removed_[v] = 1;
      d.removed_vertices.push_back(v);
    }
  d.variant = patch.two_ring ? 1 : 0;
  d.description = "native_hole: the " + std::to_string(patch.faces.size()) + " faces " +
                  (patch.two_ring ? "around the site and its neighbours" : "around the site") +
                  " removed, leaving one simple loop of " + std::to_string(patch.boundary_edges) +
                  " edges; the " + std::to_string(patch.interior.size()) + " inner vertices " +
                  (opt_.remove_orphaned_vertices ? "removed" : "left unreferenced");
  e.faces = -static_cast<int64_t>(patch.faces.size());
  if (opt_.remove_orphaned_vertices) e.vertices = -static_cast<int64_t>(patch.interior.size());
  else e.unreferenced_vertices = static_cast<int64_t>(patch.interior.size());
  e.boundary_edges = patch.boundary_edges;
  e.boundary_loops = 1;
  e.euler_characteristic = -1;
  return true;
}

// Footprint (original faces around every original vertex the defect uses) and extent.
void Injector::finish_defect(InjectedDefect& d) {
  std::vector<uint32_t> verts = footprint_;  // the site, and e.g. the patch a layer copies
  verts.push_back(d.site_vertex);
  auto take = [&](uint32_t f) {
    const uint32_t* t = tri(f);
    for (int c = 0; c < 3; ++c)
      if (t[c] < m_.vertex_count()) {
        verts.push_back(t[c]);
        const Vec3 q = pos(t[c]);
        const Vec3 centre{d.center[0], d.center[1], d.center[2]};
        if (is_finite(q)) d.extent = std::max(d.extent, norm(q - centre));
      }
  };
  for (uint32_t f : d.added_faces) take(f);
  for (uint32_t f : d.changed_faces) take(f);
  for (uint32_t f : d.removed_faces) take(f);
  std::vector<uint32_t>& out = d.original_faces;
  for (uint32_t f : d.changed_faces) out.push_back(f);
  for (uint32_t f : d.removed_faces) out.push_back(f);
  for (uint32_t v : verts)
    if (v < nv0_)
      for (std::size_t i = vf_off_[v]; i < vf_off_[v + 1]; ++i) out.push_back(vf_[i]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  std::sort(d.changed_faces.begin(), d.changed_faces.end());
  std::sort(d.removed_faces.begin(), d.removed_faces.end());
  std::sort(d.removed_vertices.begin(), d.removed_vertices.end());
}

bool Injector::pick_site(DefectKind kind, uint32_t instance, InjectedDefect& d) {
  auto try_site = [&](const Site& s) {
    d = InjectedDefect{};
    footprint_.clear();
    d.kind = kind;
    d.site_vertex = s.v;
    d.center = {s.p.x, s.p.y, s.p.z};
    return build(kind, instance, s, d);
  };
  auto accept = [&](const Site& s) {
    centers_.push_back(s.p);
    block_around(s.v);
    finish_defect(d);
  };
  for (std::size_t i = 0; i < deferred_.size(); ++i) {
    if (!spaced(deferred_[i].v)) continue;
    if (try_site(deferred_[i])) {
      const Site s = deferred_[i];
      deferred_.erase(deferred_.begin() + static_cast<std::ptrdiff_t>(i));
      accept(s);
      return true;
    }
  }
  Site s;
  while (cursor_ < perm_.size()) {
    // Lazy Fisher-Yates: the candidate order is a uniform random permutation.
    const std::size_t j = cursor_ + order_rng_.below(perm_.size() - cursor_);
    std::swap(perm_[cursor_], perm_[j]);
    const uint32_t v = perm_[cursor_++];
    if (!spaced(v) || !examine(v, s)) continue;
    if (try_site(s)) {
      accept(s);
      return true;
    }
    deferred_.push_back(s);
  }
  return false;
}

void Injector::finalize(InjectionReport& r) {
  const std::size_t nv = m_.vertex_count(), nf = m_.face_count();
  // Faces.
  std::vector<uint32_t> fmap(nf);
  std::size_t kept = 0;
  for (std::size_t f = 0; f < nf; ++f) fmap[f] = f < nf0_ && face_removed_[f] ? kRemoved : static_cast<uint32_t>(kept++);
  // Vertices.
  std::vector<uint32_t> vmap(nv);
  std::size_t vkept = 0;
  for (std::size_t v = 0; v < nv; ++v)
    vmap[v] = v < nv0_ && vertex_removed_[v] ? kRemoved : static_cast<uint32_t>(vkept++);
  if (kept != nf) {
    std::size_t o = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      if (fmap[f] == kRemoved) continue;
      for (int c = 0; c < 3; ++c) m_.triangles[3 * o + c] = m_.triangles[3 * f + c];
      if (flags_) m_.face_flags[o] = m_.face_flags[f];
      ++o;
    }
    m_.triangles.resize(3 * kept);
    if (flags_) m_.face_flags.resize(kept);
  }
  if (vkept != nv) {
    std::size_t o = 0;
    for (std::size_t v = 0; v < nv; ++v) {
      if (vmap[v] == kRemoved) continue;
      for (int c = 0; c < 3; ++c) m_.positions[3 * o + c] = m_.positions[3 * v + c];
      if (colors_)
        for (int c = 0; c < 4; ++c) m_.colors[4 * o + c] = m_.colors[4 * v + c];
      if (quality_) m_.quality[o] = m_.quality[v];
      ++o;
    }
    m_.positions.resize(3 * vkept);
    if (colors_) m_.colors.resize(4 * vkept);
    if (quality_) m_.quality.resize(vkept);
    for (uint32_t& x : m_.triangles)
      if (x < nv) x = vmap[x];  // out-of-range indices (input or placeholders) stay out of range
  }
  for (const InputBad& b : input_bad_) {
    const uint64_t x = static_cast<uint64_t>(vkept) + b.excess;
    m_.triangles[3 * static_cast<std::size_t>(fmap[b.face]) + b.corner] =
        x >= UINT32_MAX ? UINT32_MAX : static_cast<uint32_t>(x);
  }
  for (const BadIndex& b : bad_) {
    const uint32_t f = fmap[b.face];
    m_.triangles[3 * static_cast<std::size_t>(f) + 2] = b.variant == 0 ? static_cast<uint32_t>(vkept) : UINT32_MAX;
  }
  for (InjectedDefect& d : defects_) {
    for (uint32_t& f : d.added_faces) f = fmap[f];
    for (uint32_t& f : d.changed_faces) f = fmap[f];
    for (uint32_t& v : d.added_vertices) v = vmap[v];
  }
  r.face_map.assign(fmap.begin(), fmap.begin() + static_cast<std::ptrdiff_t>(nf0_));
  r.vertex_map.assign(vmap.begin(), vmap.begin() + static_cast<std::ptrdiff_t>(nv0_));
}

InjectionReport Injector::run() {
  InjectionReport r;
  build_topology();
  r.original_vertices = nv0_;
  r.original_faces = nf0_;
  r.mean_edge = mean_edge_;
  spacing_ = opt_.min_spacing > 0 ? opt_.min_spacing : 6.0 * mean_edge_;
  r.min_spacing = spacing_;
  r.requested = opt_.counts;
  perm_.resize(nv0_);
  for (std::size_t v = 0; v < nv0_; ++v) perm_[v] = static_cast<uint32_t>(v);
  for (DefectKind kind : kAllKinds) {
    const auto ki = static_cast<std::size_t>(kind);
    for (uint32_t i = 0; i < opt_.counts[ki]; ++i) {
      InjectedDefect d;
      if (!pick_site(kind, i, d)) break;
      defects_.push_back(std::move(d));
      ++r.placed[ki];
    }
  }
  finalize(r);
  r.defects = std::move(defects_);
  return r;
}

}  // namespace

const std::array<DefectKind, kDefectKindCount>& all_defect_kinds() { return kAllKinds; }

const char* defect_kind_name(DefectKind kind) {
  switch (kind) {
    case DefectKind::crack: return "crack";
    case DefectKind::duplicate_face: return "duplicate_face";
    case DefectKind::zero_area_face: return "zero_area_face";
    case DefectKind::repeated_index_face: return "repeated_index_face";
    case DefectKind::piercing_triangle: return "piercing_triangle";
    case DefectKind::fin: return "fin";
    case DefectKind::bow_tie: return "bow_tie";
    case DefectKind::floating_island: return "floating_island";
    case DefectKind::overlapping_layer: return "overlapping_layer";
    case DefectKind::flipped_patch: return "flipped_patch";
    case DefectKind::nan_vertex: return "nan_vertex";
    case DefectKind::out_of_range_index: return "out_of_range_index";
    case DefectKind::native_hole: return "native_hole";
  }
  return "?";
}

InjectionOptions InjectionOptions::only(DefectKind kind, uint32_t n, uint64_t seed) {
  InjectionOptions o;
  o.seed = seed;
  o.count(kind) = n;
  return o;
}

InjectionOptions InjectionOptions::all(uint32_t n, uint64_t seed) {
  InjectionOptions o;
  o.seed = seed;
  o.counts.fill(n);
  return o;
}

ExpectedEffect& ExpectedEffect::operator+=(const ExpectedEffect& o) {
  vertices += o.vertices;
  faces += o.faces;
  shells += o.shells;
  boundary_edges += o.boundary_edges;
  boundary_loops += o.boundary_loops;
  nonmanifold_edges += o.nonmanifold_edges;
  nonmanifold_vertices += o.nonmanifold_vertices;
  inconsistent_edges += o.inconsistent_edges;
  degenerate_faces += o.degenerate_faces;
  repeated_index_faces += o.repeated_index_faces;
  duplicate_vertices += o.duplicate_vertices;
  duplicate_faces += o.duplicate_faces;
  unreferenced_vertices += o.unreferenced_vertices;
  invalid_vertices += o.invalid_vertices;
  euler_characteristic += o.euler_characteristic;
  out_of_range_faces += o.out_of_range_faces;
  intersecting_defects += o.intersecting_defects;
  return *this;
}

ExpectedEffect InjectionReport::total_effect() const {
  ExpectedEffect t;
  for (const InjectedDefect& d : defects) t += d.effect;
  return t;
}

InjectionReport inject_defects(IndexedMesh& mesh, const InjectionOptions& options) {
  Injector injector(mesh, options);
  return injector.run();
}

std::vector<uint8_t> near_defect_faces(const IndexedMesh& original, const InjectionReport& report, double radius) {
  const std::size_t nf = original.face_count(), nv = original.vertex_count();
  std::vector<uint8_t> near(nf, 0);
  for (const InjectedDefect& d : report.defects)
    for (uint32_t f : d.original_faces)
      if (f < nf) near[f] = 1;
  auto p = [&](uint32_t v) {
    const double* q = &original.positions[3 * static_cast<std::size_t>(v)];
    return Vec3{q[0], q[1], q[2]};
  };
  for (std::size_t f = 0; f < nf; ++f) {
    if (near[f]) continue;
    const uint32_t* t = &original.triangles[3 * f];
    const bool ok = t[0] < nv && t[1] < nv && t[2] < nv && is_finite(p(t[0])) && is_finite(p(t[1])) && is_finite(p(t[2]));
    for (const InjectedDefect& d : report.defects) {
      const Vec3 c{d.center[0], d.center[1], d.center[2]};
      double dist = std::numeric_limits<double>::infinity();
      if (ok) {
        dist = norm(closest_on_triangle(c, p(t[0]), p(t[1]), p(t[2])) - c);
      } else {
        for (int k = 0; k < 3; ++k)
          if (t[k] < nv && is_finite(p(t[k]))) dist = std::min(dist, norm(p(t[k]) - c));
      }
      if (dist <= d.extent + radius) {
        near[f] = 1;
        break;
      }
    }
  }
  return near;
}

std::size_t drop_out_of_range_faces(IndexedMesh& mesh) {
  const std::size_t nv = mesh.vertex_count(), nf = mesh.face_count();
  const bool flags = mesh.face_flags.size() == nf;
  std::size_t o = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const uint32_t* t = &mesh.triangles[3 * f];
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
    for (int c = 0; c < 3; ++c) mesh.triangles[3 * o + c] = t[c];
    if (flags) mesh.face_flags[o] = mesh.face_flags[f];
    ++o;
  }
  mesh.triangles.resize(3 * o);
  if (flags) mesh.face_flags.resize(o);
  return nf - o;
}

}  // namespace gravifix::inject
