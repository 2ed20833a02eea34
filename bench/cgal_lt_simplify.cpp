#include "cgal_lt_simplify.hpp"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <stdexcept>
#include <vector>

namespace {

namespace SMS = CGAL::Surface_mesh_simplification;
using Kernel = CGAL::Simple_cartesian<double>;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;

// CGAL's count predicates count edges; the bench's targets are vertices, so a visitor counts
// the live vertices (one per collapse) and the predicate stops at the target.
struct CountVertices : SMS::Edge_collapse_visitor_base<Mesh> {
  std::size_t* live;
  explicit CountVertices(std::size_t* l) : live(l) {}
  void OnCollapsed(const Profile&, const vertex_descriptor&) { --*live; }
};

struct StopAtVertices {
  const std::size_t* live;
  std::size_t target;
  template <class F, class Profile>
  bool operator()(const F&, const Profile&, std::size_t, std::size_t) const { return *live <= target; }
};

}  // namespace

gravifix::IndexedMesh cgal_lindstrom_turk(const gravifix::IndexedMesh& in, uint64_t target) {
  Mesh m;
  std::vector<Mesh::Vertex_index> vh(in.vertex_count());
  for (std::size_t v = 0; v < in.vertex_count(); ++v)
    vh[v] = m.add_vertex(Kernel::Point_3(in.positions[3 * v], in.positions[3 * v + 1], in.positions[3 * v + 2]));
  for (std::size_t f = 0; f < in.face_count(); ++f)
    if (m.add_face(vh[in.triangles[3 * f]], vh[in.triangles[3 * f + 1]], vh[in.triangles[3 * f + 2]]) ==
        Mesh::null_face())
      throw std::runtime_error("cgal_lindstrom_turk: face " + std::to_string(f) + " is not manifold");
  std::size_t live = m.number_of_vertices();
  SMS::edge_collapse(m, StopAtVertices{&live, target},
                     CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Mesh>())
                         .get_placement(SMS::LindstromTurk_placement<Mesh>())
                         .visitor(CountVertices(&live)));
  m.collect_garbage();
  gravifix::IndexedMesh out;
  out.positions.reserve(3 * m.number_of_vertices());
  for (const auto v : m.vertices()) {
    const auto& p = m.point(v);
    out.positions.insert(out.positions.end(), {p.x(), p.y(), p.z()});
  }
  out.triangles.reserve(3 * m.number_of_faces());
  for (const auto f : m.faces())
    for (const auto v : CGAL::vertices_around_face(m.halfedge(f), m)) out.triangles.push_back(static_cast<uint32_t>(v.idx()));
  return out;
}
