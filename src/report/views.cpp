#include "views.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "../mesh/surface_distance.hpp"
#include "../stream/json_text.hpp"

namespace gravifix::report {
namespace {

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 scaled(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3 normalized(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? scaled(a, 1 / n) : Vec3{0, 0, 1};
}

// Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations (converges in a few
// sweeps for 3x3; exact enough for choosing a camera).
void jacobi(double a[3][3], double v[3][3], double w[3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v[i][j] = i == j;
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    if (off < 1e-30 * (a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2]) || off == 0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- A J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- J^T A
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < 3; ++i) w[i] = a[i][i];
}

Vec3 positive_sign(Vec3 a) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(a[std::size_t(i)]) > std::abs(a[std::size_t(k)])) k = i;
  return a[std::size_t(k)] < 0 ? scaled(a, -1) : a;
}

std::string vec_json(const Vec3& a) {
  return "[" + json_number(a[0]) + ", " + json_number(a[1]) + ", " + json_number(a[2]) + "]";
}

}  // namespace

PrincipalAxes principal_axes(const IndexedMesh& mesh) {
  const std::vector<uint8_t> on = surface_vertices(mesh);
  PrincipalAxes pa;
  double n = 0;
  Vec3 c{0, 0, 0};
  for (std::size_t v = 0; v < on.size(); ++v)
    if (on[v]) {
      for (int k = 0; k < 3; ++k) c[std::size_t(k)] += mesh.positions[3 * v + std::size_t(k)];
      n += 1;
    }
  if (n == 0) {
    pa.axes = {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
    return pa;
  }
  c = scaled(c, 1 / n);
  double m[3][3] = {};
  for (std::size_t v = 0; v < on.size(); ++v)
    if (on[v]) {
      const double d[3] = {mesh.positions[3 * v] - c[0], mesh.positions[3 * v + 1] - c[1],
                           mesh.positions[3 * v + 2] - c[2]};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m[i][j] += d[i] * d[j];
    }
  double vecs[3][3], w[3];
  jacobi(m, vecs, w);
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return w[a] > w[b] || (w[a] == w[b] && a < b); });
  pa.centroid = c;
  pa.axes[0] = positive_sign({vecs[0][order[0]], vecs[1][order[0]], vecs[2][order[0]]});
  pa.axes[1] = positive_sign({vecs[0][order[1]], vecs[1][order[1]], vecs[2][order[1]]});
  pa.axes[2] = cross(pa.axes[0], pa.axes[1]);  // a right-handed frame
  return pa;
}

std::vector<View> principal_views(const IndexedMesh& mesh, int width, int height) {
  const PrincipalAxes pa = principal_axes(mesh);
  const Vec3 &e1 = pa.axes[0], &e2 = pa.axes[1], &e3 = pa.axes[2];
  std::vector<View> views(3);
  views[0].name = "front";
  views[0].right = e1;
  views[0].up = e2;
  views[1].name = "back";
  views[1].right = scaled(e1, -1);
  views[1].up = e2;
  views[2].name = "edge";
  views[2].right = e1;
  views[2].up = e3;
  const std::vector<uint8_t> on = surface_vertices(mesh);
  for (View& view : views) {
    view.direction = cross(view.up, view.right);  // right x up = -direction
    // The light from above left of the viewer: the relief of incisions shows in both directions.
    view.light = normalized(Vec3{-view.direction[0] * 2 + view.up[0] - view.right[0] * 0.5,
                                 -view.direction[1] * 2 + view.up[1] - view.right[1] * 0.5,
                                 -view.direction[2] * 2 + view.up[2] - view.right[2] * 0.5});
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (std::size_t v = 0; v < on.size(); ++v) {
      if (!on[v]) continue;
      const Vec3 d{mesh.positions[3 * v] - pa.centroid[0], mesh.positions[3 * v + 1] - pa.centroid[1],
                   mesh.positions[3 * v + 2] - pa.centroid[2]};
      const double x[3] = {dot(d, view.right), dot(d, view.up), dot(d, view.direction)};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], x[k]);
        hi[k] = std::max(hi[k], x[k]);
      }
    }
    if (!(lo[0] <= hi[0])) {
      for (int k = 0; k < 3; ++k) lo[k] = -1, hi[k] = 1;
    }
    // The camera plane sits in front of the model (rays start there and go along `direction`).
    for (int k = 0; k < 3; ++k)
      view.center[std::size_t(k)] = pa.centroid[std::size_t(k)] + view.right[std::size_t(k)] * (lo[0] + hi[0]) / 2 +
                                    view.up[std::size_t(k)] * (lo[1] + hi[1]) / 2 +
                                    view.direction[std::size_t(k)] * (lo[2] - 0.05 * (hi[2] - lo[2]) - 1e-9);
    const double w = std::max((hi[0] - lo[0]) / 2, 1e-12) * 1.05, h = std::max((hi[1] - lo[1]) / 2, 1e-12) * 1.05;
    const double aspect = double(width) / double(height);
    view.half_width = std::max(w, h * aspect);
    view.half_height = view.half_width / aspect;
  }
  return views;
}

std::string view_json(const View& v) {
  std::ostringstream s;
  s << "{\"name\": " << json_string(v.name) << ", \"projection\": \"orthographic\", \"center\": " << vec_json(v.center)
    << ", \"direction\": " << vec_json(v.direction) << ", \"right\": " << vec_json(v.right)
    << ", \"up\": " << vec_json(v.up) << ", \"half_width\": " << json_number(v.half_width)
    << ", \"half_height\": " << json_number(v.half_height) << ", \"light\": " << vec_json(v.light) << "}";
  return s.str();
}

}  // namespace gravifix::report
