// The robust box of a scan's vertices and the count of vertices far outside it.
#include "vertex_extent.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace gravifix {

namespace {

constexpr uint64_t kSample = uint64_t(1) << 18;

bool finite3(const double p[3]) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

double quantile(std::vector<double>& v, double q) {
  const std::size_t k = static_cast<std::size_t>(q * double(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

VertexExtent measure_vertex_extent(uint64_t vertices, const std::function<void(uint64_t v, double p[3])>& position) {
  VertexExtent e;
  if (vertices == 0) return e;
  const uint64_t stride = std::max<uint64_t>(1, vertices / kSample);
  std::vector<double> axis[3];
  for (uint64_t v = 0; v < vertices; v += stride) {
    double p[3];
    position(v, p);
    if (!finite3(p)) continue;
    for (int k = 0; k < 3; ++k) axis[k].push_back(p[k]);
  }
  if (axis[0].empty()) return e;
  double* q1 = e.q1;
  double* q3 = e.q3;
  double widest = 0;
  for (int k = 0; k < 3; ++k) {
    q1[k] = quantile(axis[k], 0.25);
    q3[k] = quantile(axis[k], 0.75);
    widest = std::max(widest, q3[k] - q1[k]);
  }
  for (int k = 0; k < 3; ++k) {
    // A flat axis (a planar scan) takes the widest axis's spread: it is one scan, not a line.
    const double spread = std::max(q3[k] - q1[k], widest);
    e.lo[k] = q1[k] - VertexExtent::kBoxSpans * spread;
    e.hi[k] = q3[k] + VertexExtent::kBoxSpans * spread;
  }
  for (uint64_t v = 0; v < vertices; ++v) {
    double p[3];
    position(v, p);
    if (!finite3(p)) continue;
    ++e.finite;
    bool far = false;
    for (int k = 0; k < 3; ++k)
      far |= p[k] < e.lo[k] || p[k] > e.hi[k] || std::fabs(p[k]) > VertexExtent::kAbsurd;
    e.far += far;
  }
  return e;
}

VertexExtent measure_vertex_extent(const IndexedMesh& mesh) {
  return measure_vertex_extent(mesh.vertex_count(), [&](uint64_t v, double p[3]) {
    for (int k = 0; k < 3; ++k) p[k] = mesh.positions[3 * v + k];
  });
}

std::string misread_message(const std::string& path, const VertexExtent& e) {
  std::ostringstream s;
  s.precision(3);
  s << path << ": " << e.far << " of " << e.finite << " vertices lie far outside the extent of the rest (x "
    << e.lo[0] << ".." << e.hi[0] << ", y " << e.lo[1] << ".." << e.hi[1] << ", z " << e.lo[2] << ".." << e.hi[2]
    << "): the vertex records were probably misread (a header that declares another property order or type than "
       "the data has)";
  return s.str();
}

}  // namespace gravifix
