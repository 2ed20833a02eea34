// Exact orient2d / orient3d signs on double inputs.
//
// Method: J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric
// Predicates", Discrete & Computational Geometry 18(3):305-363, 1997. Each predicate first
// evaluates the determinant in plain double arithmetic together with a forward error bound
// (a semi-static filter: the bound is a constant times the "permanent", the same expression with
// absolute values). When the computed value exceeds the bound its sign is certain; otherwise
// the determinant is recomputed exactly as a floating-point expansion (a sum of non-overlapping
// doubles) and the sign of its most significant component is returned. The expansion
// arithmetic below is written from the theorems of that paper; it is not a copy of predicates.c.
//
// Preconditions (documented in one place because every guarantee rests on them):
//  - IEEE-754 binary64 arithmetic, round-to-nearest-even, no -ffast-math, no x87 extended
//    precision (x86-64 SSE2 is fine). FMA contraction would not break the filter bounds (it only
//    removes roundings) and std::fma is used on purpose for the exact products.
//  - No overflow and no underflow: the products of up to three coordinate differences, and the
//    roundoff tails of those products, must stay in the normal double range. Any finite inputs
//    with magnitudes roughly within 1e-60..1e60 satisfy this; scan coordinates (1e-3..1e4, whose
//    smallest non-zero differences are ~1e-19) are far inside it.
#include "exact_predicates.hpp"

#include <cmath>

#if defined(__FAST_MATH__)
#error "exact_predicates.cpp relies on IEEE semantics: do not compile it with -ffast-math"
#endif

namespace gravifix::exact {
namespace {

// Unit roundoff of binary64: |fl(x op y) - (x op y)| <= kEps * |fl(x op y)| without underflow.
constexpr double kEps = 0x1p-53;

// Filter constants, derived as follows (gamma_k = k*eps/(1-k*eps) is the classic bound for k
// successive roundings).
// orient2d: every leaf product (a_x-c_x)(b_y-c_y) passes through 4 roundings (two differences,
// the product, the final subtraction), so |det_computed - det| <= gamma_4 * P where P is the
// exact permanent; the computed permanent (4 roundings of non-negative terms) satisfies
// P <= P_computed / (1-4eps). gamma_4/(1-4eps) < 4eps(1+9eps), and multiplying the computed
// permanent by 5eps (itself rounded once more) still exceeds that, so 5eps is safe.
// orient3d: 8 roundings per leaf (three differences, two products, one subtraction of the 2x2
// minor, two additions), the same argument gives 8eps(1+17eps) < 9eps(1-eps).
constexpr double kOrient2dBound = 5.0 * kEps;
constexpr double kOrient3dBound = 9.0 * kEps;

// ---- Error-free transformations -------------------------------------------------------------

// x + y == a + b exactly, x = fl(a + b) (Knuth's branch-free Two-Sum).
inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double b_virtual = x - a;
  const double a_virtual = x - b_virtual;
  y = (a - a_virtual) + (b - b_virtual);
}

// x + y == a - b exactly, x = fl(a - b).
inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  const double b_virtual = a - x;
  const double a_virtual = x + b_virtual;
  y = (a - a_virtual) + (b_virtual - b);
}

// x + y == a * b exactly: the fused multiply-add returns the exact low part of the product.
inline void two_product(double a, double b, double& x, double& y) {
  x = a * b;
  y = std::fma(a, b, -x);
}

// ---- Expansions ------------------------------------------------------------------------------
// An expansion is an array of doubles e[0..n) sorted by increasing magnitude whose components do
// not overlap (strongly non-overlapping under round-to-even, Shewchuk sec. 2). Its value is the
// exact sum of the components; the last (largest) component carries the sign. All routines
// drop zero components, and represent zero as the single component 0, so n >= 1 always.

// The largest expansion built here: orient3d's full exact determinant has at most
// 3 (terms) * 2 (difference) * 2 * 16 (minor) = 192 components.
constexpr int kMaxExpansion = 192;

// h = e * b (Shewchuk's Theorem 19, scale-expansion, with zero elimination). h has room for 2n.
int scale_expansion(int n, const double* e, double b, double* h) {
  double q, low;
  two_product(e[0], b, q, low);
  int m = 0;
  if (low != 0.0) h[m++] = low;
  for (int i = 1; i < n; ++i) {
    double product_high, product_low;
    two_product(e[i], b, product_high, product_low);
    double sum, tail;
    two_sum(q, product_low, sum, tail);
    if (tail != 0.0) h[m++] = tail;
    // Two-Sum rather than the cheaper Fast-Two-Sum: identical result where the latter's
    // precondition holds, and no reliance on it.
    two_sum(product_high, sum, q, tail);
    if (tail != 0.0) h[m++] = tail;
  }
  if (q != 0.0 || m == 0) h[m++] = q;
  return m;
}

// h = e + f (Shewchuk's Theorem 13, fast-expansion-sum: merge the components by magnitude, then
// one pass of Two-Sum, with zero elimination). h has room for ne + nf.
int expansion_sum(int ne, const double* e, int nf, const double* f, double* h) {
  int i = 0;
  int j = 0;
  auto next = [&]() {
    if (j >= nf || (i < ne && std::fabs(e[i]) < std::fabs(f[j]))) return e[i++];
    return f[j++];
  };
  double q = next();
  int m = 0;
  for (int k = 1; k < ne + nf; ++k) {
    double sum, tail;
    two_sum(q, next(), sum, tail);
    if (tail != 0.0) h[m++] = tail;
    q = sum;
  }
  if (q != 0.0 || m == 0) h[m++] = q;
  return m;
}

void negate(int n, double* e) {
  for (int i = 0; i < n; ++i) e[i] = -e[i];
}

// h = e * f, as the sum over f's components of scaled copies of e. f is short here (a
// difference, <= 2 components) so the quadratic accumulation is cheap. h has room for 2*ne*nf.
int expansion_product(int ne, const double* e, int nf, const double* f, double* h) {
  double scaled[2 * kMaxExpansion];
  double acc[kMaxExpansion];
  int nh = scale_expansion(ne, e, f[0], h);
  for (int k = 1; k < nf; ++k) {
    const int ns = scale_expansion(ne, e, f[k], scaled);
    for (int t = 0; t < nh; ++t) acc[t] = h[t];
    nh = expansion_sum(nh, acc, ns, scaled, h);
  }
  return nh;
}

inline int expansion_sign(int n, const double* e) {
  const double top = e[n - 1];
  return (top > 0.0) - (top < 0.0);
}

// The exact difference a - b as an expansion of 1 or 2 components.
inline int exact_difference(double a, double b, double* h) {
  double x, y;
  two_diff(a, b, x, y);
  if (y == 0.0) {
    h[0] = x;
    return 1;
  }
  h[0] = y;
  h[1] = x;
  return 2;
}

// Exact 2x2 determinant p*s - q*r of four expansions of <= 2 components each: <= 16 components.
int exact_minor(int np, const double* p, int ns, const double* s, int nq, const double* q, int nr,
                const double* r, double* h) {
  double ps[8];
  double qr[8];
  const int nps = expansion_product(np, p, ns, s, ps);
  const int nqr = expansion_product(nq, q, nr, r, qr);
  negate(nqr, qr);
  return expansion_sum(nps, ps, nqr, qr, h);
}

int orient2d_exact(const double a[2], const double b[2], const double c[2]) {
  double acx[2], acy[2], bcx[2], bcy[2];
  const int nacx = exact_difference(a[0], c[0], acx);
  const int nacy = exact_difference(a[1], c[1], acy);
  const int nbcx = exact_difference(b[0], c[0], bcx);
  const int nbcy = exact_difference(b[1], c[1], bcy);
  double det[16];
  const int n = exact_minor(nacx, acx, nbcy, bcy, nacy, acy, nbcx, bcx, det);
  return expansion_sign(n, det);
}

// det [a-d; b-d; c-d] = adx*(bdy*cdz - bdz*cdy) + bdx*(cdy*adz - cdz*ady) + cdx*(ady*bdz - adz*bdy)
int orient3d_exact(const double a[3], const double b[3], const double c[3], const double d[3]) {
  double ad[3][2], bd[3][2], cd[3][2];
  int nad[3], nbd[3], ncd[3];
  for (int k = 0; k < 3; ++k) {
    nad[k] = exact_difference(a[k], d[k], ad[k]);
    nbd[k] = exact_difference(b[k], d[k], bd[k]);
    ncd[k] = exact_difference(c[k], d[k], cd[k]);
  }
  double minor[16];
  double term[3][64];
  int nterm[3];
  // x-cofactor of a: bdy*cdz - bdz*cdy
  int nm = exact_minor(nbd[1], bd[1], ncd[2], cd[2], nbd[2], bd[2], ncd[1], cd[1], minor);
  nterm[0] = expansion_product(nm, minor, nad[0], ad[0], term[0]);
  // x-cofactor of b: cdy*adz - cdz*ady
  nm = exact_minor(ncd[1], cd[1], nad[2], ad[2], ncd[2], cd[2], nad[1], ad[1], minor);
  nterm[1] = expansion_product(nm, minor, nbd[0], bd[0], term[1]);
  // x-cofactor of c: ady*bdz - adz*bdy
  nm = exact_minor(nad[1], ad[1], nbd[2], bd[2], nad[2], ad[2], nbd[1], bd[1], minor);
  nterm[2] = expansion_product(nm, minor, ncd[0], cd[0], term[2]);

  double partial[128];
  double det[kMaxExpansion];
  const int np = expansion_sum(nterm[0], term[0], nterm[1], term[1], partial);
  const int n = expansion_sum(np, partial, nterm[2], term[2], det);
  return expansion_sign(n, det);
}

}  // namespace

int orient2d(const double a[2], const double b[2], const double c[2]) {
  const double left = (a[0] - c[0]) * (b[1] - c[1]);
  const double right = (a[1] - c[1]) * (b[0] - c[0]);
  const double det = left - right;
  const double permanent = std::fabs(left) + std::fabs(right);
  if (std::fabs(det) > kOrient2dBound * permanent) return (det > 0.0) - (det < 0.0);
  // A zero computed permanent means every product had an exactly zero factor (a computed
  // difference of doubles is zero only when they are equal), hence an exactly zero determinant.
  if (permanent == 0.0) return 0;
  return orient2d_exact(a, b, c);
}

int orient3d(const double a[3], const double b[3], const double c[3], const double d[3]) {
  const double adx = a[0] - d[0], ady = a[1] - d[1], adz = a[2] - d[2];
  const double bdx = b[0] - d[0], bdy = b[1] - d[1], bdz = b[2] - d[2];
  const double cdx = c[0] - d[0], cdy = c[1] - d[1], cdz = c[2] - d[2];
  const double bdycdz = bdy * cdz, bdzcdy = bdz * cdy;
  const double cdyadz = cdy * adz, cdzady = cdz * ady;
  const double adybdz = ady * bdz, adzbdy = adz * bdy;
  const double det = adx * (bdycdz - bdzcdy) + bdx * (cdyadz - cdzady) + cdx * (adybdz - adzbdy);
  const double permanent = std::fabs(adx) * (std::fabs(bdycdz) + std::fabs(bdzcdy)) +
                           std::fabs(bdx) * (std::fabs(cdyadz) + std::fabs(cdzady)) +
                           std::fabs(cdx) * (std::fabs(adybdz) + std::fabs(adzbdy));
  if (std::fabs(det) > kOrient3dBound * permanent) return (det > 0.0) - (det < 0.0);
  // Same argument as orient2d: e.g. four points on an axis-aligned plane end here cheaply.
  if (permanent == 0.0) return 0;
  return orient3d_exact(a, b, c, d);
}

bool collinear3d(const double a[3], const double b[3], const double c[3]) {
  // The three points are collinear iff the cross product (b-a)x(c-a) vanishes, and its
  // components are exactly the orient2d determinants of the three coordinate-plane projections.
  const double axy[2] = {a[0], a[1]}, bxy[2] = {b[0], b[1]}, cxy[2] = {c[0], c[1]};
  if (orient2d(axy, bxy, cxy) != 0) return false;
  const double ayz[2] = {a[1], a[2]}, byz[2] = {b[1], b[2]}, cyz[2] = {c[1], c[2]};
  if (orient2d(ayz, byz, cyz) != 0) return false;
  const double azx[2] = {a[2], a[0]}, bzx[2] = {b[2], b[0]}, czx[2] = {c[2], c[0]};
  return orient2d(azx, bzx, czx) == 0;
}

}  // namespace gravifix::exact
