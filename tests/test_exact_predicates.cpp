// Exact orient2d / orient3d / collinear3d: known signs, configurations where the naive double
// evaluation gets the sign wrong (Kettner, Mehlhorn, Pion, Schirra, Yap, "Classroom examples of
// robustness problems in geometric computations", CGTA 40(1), 2008), and exact zeros.
// The reference is an independent exact evaluation: every double is an integer times a power of
// two, so after scaling all inputs to a common exponent the determinant is an integer
// polynomial, evaluated here with a small arbitrary-precision integer type.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "mesh/exact_predicates.hpp"

namespace {

using gravifix::exact::collinear3d;
using gravifix::exact::orient2d;
using gravifix::exact::orient3d;

// Sign-magnitude integer, base 2^32 little-endian; just enough for the reference determinants.
struct BigInt {
  int sign = 0;  // -1, 0, +1
  std::vector<uint32_t> mag;

  static int compare_magnitude(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
    if (a.size() != b.size()) return a.size() < b.size() ? -1 : 1;
    for (std::size_t i = a.size(); i-- > 0;)
      if (a[i] != b[i]) return a[i] < b[i] ? -1 : 1;
    return 0;
  }
  static void trim(std::vector<uint32_t>& a) {
    while (!a.empty() && a.back() == 0) a.pop_back();
  }
  static std::vector<uint32_t> add_magnitude(const std::vector<uint32_t>& a,
                                             const std::vector<uint32_t>& b) {
    std::vector<uint32_t> r(std::max(a.size(), b.size()) + 1, 0);
    uint64_t carry = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const uint64_t s = carry + (i < a.size() ? a[i] : 0) + (i < b.size() ? b[i] : 0);
      r[i] = static_cast<uint32_t>(s);
      carry = s >> 32;
    }
    trim(r);
    return r;
  }
  // |a| >= |b|
  static std::vector<uint32_t> sub_magnitude(const std::vector<uint32_t>& a,
                                             const std::vector<uint32_t>& b) {
    std::vector<uint32_t> r(a.size(), 0);
    int64_t borrow = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      int64_t d = static_cast<int64_t>(a[i]) - borrow - (i < b.size() ? b[i] : 0);
      borrow = d < 0;
      if (d < 0) d += int64_t{1} << 32;
      r[i] = static_cast<uint32_t>(d);
    }
    trim(r);
    return r;
  }

  friend BigInt operator-(BigInt a) {
    a.sign = -a.sign;
    return a;
  }
  friend BigInt operator+(const BigInt& a, const BigInt& b) {
    if (a.sign == 0) return b;
    if (b.sign == 0) return a;
    BigInt r;
    if (a.sign == b.sign) {
      r.sign = a.sign;
      r.mag = add_magnitude(a.mag, b.mag);
      return r;
    }
    const int c = compare_magnitude(a.mag, b.mag);
    if (c == 0) return r;
    r.sign = c > 0 ? a.sign : b.sign;
    r.mag = c > 0 ? sub_magnitude(a.mag, b.mag) : sub_magnitude(b.mag, a.mag);
    return r;
  }
  friend BigInt operator-(const BigInt& a, const BigInt& b) { return a + (-b); }
  friend BigInt operator*(const BigInt& a, const BigInt& b) {
    BigInt r;
    if (a.sign == 0 || b.sign == 0) return r;
    r.sign = a.sign * b.sign;
    r.mag.assign(a.mag.size() + b.mag.size(), 0);
    for (std::size_t i = 0; i < a.mag.size(); ++i) {
      uint64_t carry = 0;
      for (std::size_t j = 0; j < b.mag.size(); ++j) {
        const uint64_t t = uint64_t{a.mag[i]} * b.mag[j] + r.mag[i + j] + carry;
        r.mag[i + j] = static_cast<uint32_t>(t);
        carry = t >> 32;
      }
      std::size_t k = i + b.mag.size();
      while (carry) {
        const uint64_t t = uint64_t{r.mag[k]} + carry;
        r.mag[k++] = static_cast<uint32_t>(t);
        carry = t >> 32;
      }
    }
    trim(r.mag);
    return r;
  }
};

// x == mantissa * 2^exponent with |mantissa| < 2^53.
int exponent_of(double x) {
  if (x == 0.0) return std::numeric_limits<int>::max();
  int e;
  std::frexp(x, &e);
  return e - 53;
}

// x / 2^common_exponent as an exact integer (common_exponent <= exponent_of(x)).
BigInt to_big(double x, int common_exponent) {
  BigInt r;
  if (x == 0.0) return r;
  int e;
  const double f = std::frexp(x, &e);
  int64_t m = static_cast<int64_t>(std::ldexp(f, 53));
  r.sign = m < 0 ? -1 : 1;
  uint64_t u = static_cast<uint64_t>(m < 0 ? -m : m);
  const int shift = e - 53 - common_exponent;
  // Place u << shift into 32-bit limbs.
  r.mag.assign(static_cast<std::size_t>(shift / 32 + 3), 0);
  const int limb = shift / 32, bit = shift % 32;
  const unsigned __int128 v = static_cast<unsigned __int128>(u) << bit;
  for (int k = 0; k < 3; ++k) r.mag[static_cast<std::size_t>(limb + k)] = static_cast<uint32_t>(v >> (32 * k));
  BigInt::trim(r.mag);
  return r;
}

int common_exponent(std::initializer_list<const double*> points, int dim) {
  int e = std::numeric_limits<int>::max();
  for (const double* p : points)
    for (int k = 0; k < dim; ++k) e = std::min(e, exponent_of(p[k]));
  return e == std::numeric_limits<int>::max() ? 0 : e;
}

int reference_orient2d(const double a[2], const double b[2], const double c[2]) {
  const int e = common_exponent({a, b, c}, 2);
  const BigInt acx = to_big(a[0], e) - to_big(c[0], e), acy = to_big(a[1], e) - to_big(c[1], e);
  const BigInt bcx = to_big(b[0], e) - to_big(c[0], e), bcy = to_big(b[1], e) - to_big(c[1], e);
  return (acx * bcy - acy * bcx).sign;
}

int reference_orient3d(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const int e = common_exponent({a, b, c, d}, 3);
  BigInt ad[3], bd[3], cd[3];
  for (int k = 0; k < 3; ++k) {
    ad[k] = to_big(a[k], e) - to_big(d[k], e);
    bd[k] = to_big(b[k], e) - to_big(d[k], e);
    cd[k] = to_big(c[k], e) - to_big(d[k], e);
  }
  const BigInt det = ad[0] * (bd[1] * cd[2] - bd[2] * cd[1]) +
                     bd[0] * (cd[1] * ad[2] - cd[2] * ad[1]) +
                     cd[0] * (ad[1] * bd[2] - ad[2] * bd[1]);
  return det.sign;
}

int naive_sign(double v) { return (v > 0) - (v < 0); }

// The textbook double evaluations, pivoting on the first point as Kettner et al. do.
int naive_orient2d(const double p[2], const double q[2], const double r[2]) {
  return naive_sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]));
}
int naive_orient3d(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const double adx = a[0] - d[0], ady = a[1] - d[1], adz = a[2] - d[2];
  const double bdx = b[0] - d[0], bdy = b[1] - d[1], bdz = b[2] - d[2];
  const double cdx = c[0] - d[0], cdy = c[1] - d[1], cdz = c[2] - d[2];
  return naive_sign(adx * (bdy * cdz - bdz * cdy) + bdx * (cdy * adz - cdz * ady) +
                    cdx * (ady * bdz - adz * bdy));
}

double step(double x, int ulps) {
  const double toward = ulps > 0 ? std::numeric_limits<double>::infinity()
                                 : -std::numeric_limits<double>::infinity();
  for (int i = 0; i < std::abs(ulps); ++i) x = std::nextafter(x, toward);
  return x;
}

}  // namespace

TEST_CASE("orient2d: basic signs", "[exact]") {
  const double a[2] = {0, 0}, b[2] = {1, 0}, c[2] = {0, 1}, d[2] = {2, 0};
  CHECK(orient2d(a, b, c) == 1);
  CHECK(orient2d(a, c, b) == -1);
  CHECK(orient2d(b, c, a) == 1);
  CHECK(orient2d(a, b, d) == 0);
  CHECK(orient2d(a, a, c) == 0);
  CHECK(orient2d(a, a, a) == 0);
}

TEST_CASE("orient3d: basic signs follow Shewchuk's convention", "[exact]") {
  const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0};
  const double below[3] = {0.2, 0.2, -1}, above[3] = {0.2, 0.2, 1}, on[3] = {5, -3, 0};
  CHECK(orient3d(a, b, c, below) == 1);
  CHECK(orient3d(a, b, c, above) == -1);
  CHECK(orient3d(a, c, b, below) == -1);
  CHECK(orient3d(a, b, c, on) == 0);
  CHECK(orient3d(a, a, c, above) == 0);
}

TEST_CASE("orient2d: Kettner et al. near-collinear grid, naive evaluation fails", "[exact]") {
  // p = (0.5 + x u, 0.5 + y u), u = 2^-53 (one ulp of 0.5), against a line through q and r.
  const double u = std::ldexp(1.0, -53);
  struct Line {
    double q[2], r[2];
  };
  const Line lines[] = {
      {{12, 12}, {24, 24}},
      {{17.300000000000001, 17.300000000000001}, {24.00000000000005, 24.0000000000000053}},
      {{8.8000000000000007, 8.8000000000000007}, {12.1, 12.1}},
  };
  long naive_wrong = 0, total = 0;
  for (const Line& line : lines) {
    for (int x = 0; x < 256; ++x) {
      for (int y = 0; y < 256; ++y) {
        const double p[2] = {0.5 + x * u, 0.5 + y * u};
        const int ref = reference_orient2d(p, line.q, line.r);
        REQUIRE(orient2d(p, line.q, line.r) == ref);
        REQUIRE(orient2d(line.q, line.r, p) == ref);
        REQUIRE(orient2d(line.r, p, line.q) == ref);
        REQUIRE(orient2d(line.q, p, line.r) == -ref);
        naive_wrong += naive_orient2d(p, line.q, line.r) != ref;
        ++total;
      }
    }
  }
  INFO("naive wrong signs: " << naive_wrong << " of " << total);
  CHECK(naive_wrong > 1000);  // the test really exercises the exact path
}

TEST_CASE("orient2d: integer inputs scaled by powers of two, against __int128", "[exact]") {
  // a, b = a + 4 dir, c = a + t dir + m j with dir x j = gcd(dir) = 1 (Bezout): the determinant
  // is exactly 4m, tiny next to the ~2^92 products, so the filter cannot decide and naive
  // evaluation is often wrong.
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int64_t> coord(-(int64_t{1} << 46), int64_t{1} << 46);
  std::uniform_int_distribution<int64_t> direction(-(int64_t{1} << 44), int64_t{1} << 44);
  std::uniform_int_distribution<int> scale(-60, 40);
  std::uniform_int_distribution<int> multiple(1, 3);
  std::uniform_int_distribution<int> offset(-1, 1);
  long naive_wrong = 0, zeros = 0, tested = 0;
  while (tested < 20000) {
    const int64_t p = direction(rng), q = direction(rng);
    // Extended Euclid: x p + y q = g.
    int64_t r0 = p, r1 = q, x0 = 1, x1 = 0, y0 = 0, y1 = 1;
    while (r1 != 0) {
      const int64_t k = r0 / r1;
      r0 -= k * r1;
      std::swap(r0, r1);
      x0 -= k * x1;
      std::swap(x0, x1);
      y0 -= k * y1;
      std::swap(y0, y1);
    }
    if (r0 != 1 && r0 != -1) continue;
    // dir = (p, q), j = (-y0, x0) * r0: p*x0*r0 + q*y0*r0 = r0^2 = 1.
    const int64_t dir[2] = {p, q}, j[2] = {-y0 * r0, x0 * r0};
    const int64_t ia[2] = {coord(rng), coord(rng)};
    const int t = multiple(rng), m = offset(rng);
    int64_t ib[2], ic[2];
    for (int k = 0; k < 2; ++k) {
      ib[k] = ia[k] + 4 * dir[k];
      ic[k] = ia[k] + t * dir[k] + m * j[k];
    }
    const int s = scale(rng);
    auto scaled = [&](int64_t v) { return std::ldexp(static_cast<double>(v), s); };
    const double a[2] = {scaled(ia[0]), scaled(ia[1])};
    const double b[2] = {scaled(ib[0]), scaled(ib[1])};
    const double c[2] = {scaled(ic[0]), scaled(ic[1])};
    // |inputs| < 2^49: exact in double; differences < 2^50, products < 2^100.
    const __int128 det = static_cast<__int128>(ia[0] - ic[0]) * (ib[1] - ic[1]) -
                         static_cast<__int128>(ia[1] - ic[1]) * (ib[0] - ic[0]);
    REQUIRE(det == 4 * m);
    const int ref = (det > 0) - (det < 0);
    REQUIRE(orient2d(a, b, c) == ref);
    REQUIRE(orient2d(b, a, c) == -ref);
    REQUIRE(orient2d(c, a, b) == ref);
    naive_wrong += naive_orient2d(a, b, c) != ref;
    zeros += ref == 0;
    ++tested;
  }
  INFO("naive wrong: " << naive_wrong << ", zeros: " << zeros);
  CHECK(naive_wrong > 1000);
  CHECK(zeros > 1000);
}

TEST_CASE("orient3d: near-coplanar points with ulp perturbations", "[exact]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> coord(-1000.0, 1000.0);
  std::uniform_real_distribution<double> param(-2.0, 2.0);
  std::uniform_int_distribution<int> ulps(-4, 4);
  long naive_wrong = 0, zeros = 0, total = 0;
  for (int iter = 0; iter < 30000; ++iter) {
    double a[3], b[3], c[3], d[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = coord(rng);
      b[k] = coord(rng);
      c[k] = coord(rng);
    }
    // d is the rounded image of a point of the plane abc, then nudged by a few ulps.
    const double s = param(rng), t = param(rng);
    for (int k = 0; k < 3; ++k) d[k] = step(a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]), ulps(rng));
    const int ref = reference_orient3d(a, b, c, d);
    REQUIRE(orient3d(a, b, c, d) == ref);
    REQUIRE(orient3d(b, a, c, d) == -ref);
    REQUIRE(orient3d(d, a, b, c) == -ref);  // odd permutation of four points
    REQUIRE(orient3d(b, c, d, a) == -ref);
    naive_wrong += naive_orient3d(a, b, c, d) != ref;
    zeros += ref == 0;
    ++total;
  }
  INFO("naive wrong: " << naive_wrong << " of " << total << ", exact zeros " << zeros);
  CHECK(naive_wrong > 100);
}

TEST_CASE("orient3d: scan-like magnitudes and tiny offsets", "[exact]") {
  // Coordinates around 1e4 and 1e-3 with differences down to a single ulp.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> ulps(-2, 2);
  for (double magnitude : {1e-3, 1.0, 1e4}) {
    for (int iter = 0; iter < 5000; ++iter) {
      double p[4][3];
      const double base[3] = {magnitude * unit(rng), magnitude * unit(rng), magnitude * unit(rng)};
      for (auto& q : p)
        for (int k = 0; k < 3; ++k) q[k] = step(base[k], ulps(rng) * (1 + iter % 7));
      const int ref = reference_orient3d(p[0], p[1], p[2], p[3]);
      REQUIRE(orient3d(p[0], p[1], p[2], p[3]) == ref);
      const double a2[2] = {p[0][0], p[0][1]}, b2[2] = {p[1][0], p[1][1]}, c2[2] = {p[2][0], p[2][1]};
      REQUIRE(orient2d(a2, b2, c2) == reference_orient2d(a2, b2, c2));
    }
  }
}

TEST_CASE("orient3d: exact zeros on planes with non-representable-looking coordinates", "[exact]") {
  // Points (x, y, x + y) with x, y of 26 significant bits: x + y is exact, so the points lie
  // exactly on the plane z = x + y, yet the products in the determinant need far more bits.
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> mant(1, (int64_t{1} << 26) - 1);
  std::uniform_int_distribution<int> sign(0, 1);
  long naive_nonzero = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    double p[4][3];
    for (auto& q : p) {
      q[0] = std::ldexp(static_cast<double>(mant(rng)) * (sign(rng) ? 1 : -1), -20);
      q[1] = std::ldexp(static_cast<double>(mant(rng)) * (sign(rng) ? 1 : -1), -20);
      q[2] = q[0] + q[1];
    }
    REQUIRE(orient3d(p[0], p[1], p[2], p[3]) == 0);
    REQUIRE(orient3d(p[3], p[1], p[0], p[2]) == 0);
    naive_nonzero += naive_orient3d(p[0], p[1], p[2], p[3]) != 0;
  }
  INFO("naive non-zero: " << naive_nonzero);
  CHECK(naive_nonzero > 0);

  // Points on the line x = t, y = 2t, z = 4t through the origin (doubling is exact) for
  // t = 0.1, 1/3, ...: every four are coplanar, every three collinear.
  const double ts[] = {0.1, 1.0 / 3.0, 0.7, 12.345678, -3.3, 1e-3 * 17, 9876.54321};
  std::vector<std::vector<double>> pts;
  for (double t : ts) pts.push_back({t, 2 * t, 4 * t});
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = 0; j < pts.size(); ++j)
      for (std::size_t k = 0; k < pts.size(); ++k) {
        REQUIRE(collinear3d(pts[i].data(), pts[j].data(), pts[k].data()));
        const double off[3] = {5.5, -1.25, 0.1};
        REQUIRE(orient3d(pts[i].data(), pts[j].data(), pts[k].data(), off) == 0);
      }
}

TEST_CASE("collinear3d", "[exact]") {
  const double a[3] = {0.1, 0.2, 0.4}, b[3] = {0.3, 0.6, 1.2};
  const double o[3] = {0, 0, 0};
  const double a2[3] = {0.1, 0.2, 0.4}, a4[3] = {0.2, 0.4, 0.8};  // exact multiples
  CHECK(collinear3d(o, a2, a4));
  CHECK(collinear3d(a, a, a));
  CHECK(collinear3d(a, a, b));
  const double x[3] = {1, 0, 0}, y[3] = {0, 1, 0};
  CHECK_FALSE(collinear3d(o, x, y));
  // Nudging one coordinate by one ulp breaks collinearity; the reference decides each case.
  for (int k = 0; k < 3; ++k) {
    double n[3] = {a4[0], a4[1], a4[2]};
    n[k] = std::nextafter(n[k], 1.0);
    CHECK_FALSE(collinear3d(o, a2, n));
  }
  // Cross-check against the projections' reference orient2d on near-collinear triples.
  std::mt19937_64 rng(9);
  std::uniform_int_distribution<int> ulps(-1, 1);
  long collinear_count = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    double p[3][3];
    for (int i = 0; i < 3; ++i) {
      const double t = 0.25 * (iter % 13) + i;
      p[i][0] = step(t, ulps(rng));
      p[i][1] = step(2 * t, ulps(rng));
      p[i][2] = step(4 * t, ulps(rng));
    }
    bool ref = true;
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const double q0[2] = {p[0][u], p[0][v]}, q1[2] = {p[1][u], p[1][v]}, q2[2] = {p[2][u], p[2][v]};
      ref = ref && reference_orient2d(q0, q1, q2) == 0;
    }
    REQUIRE(collinear3d(p[0], p[1], p[2]) == ref);
    collinear_count += ref;
  }
  CHECK(collinear_count > 0);
}
