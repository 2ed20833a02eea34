#pragma once
// Ray-cast pictures of a triangle mesh with Embree: one orthographic ray per pixel centre, flat
// Lambert shading plus ambient, two-sided. Each pixel depends only on its own ray, so a picture is
// the same whatever the thread count (the rows are traced in parallel with TBB).
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/indexed_mesh.hpp"
#include "image.hpp"
#include "views.hpp"

namespace gravifix::report {

inline constexpr uint32_t kNoHit = UINT32_MAX;

/// What each pixel's ray hit: the face (kNoHit for the background), the barycentric coordinates
/// of the hit on it (corner 0 has weight 1 - u - v) and its depth along the view direction.
struct Hits {
  int width = 0, height = 0;
  std::vector<uint32_t> face;
  std::vector<float> u, v, depth;
  std::size_t pixels() const { return face.size(); }
};

/// An Embree scene of one mesh, built once for several views. Faces with a NaN/Inf corner or an
/// index out of range are never hit. `mesh` must outlive the scene.
class RenderScene {
 public:
  explicit RenderScene(const IndexedMesh& mesh);
  ~RenderScene();
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;
  Hits trace(const View& view, int width, int height) const;
  const IndexedMesh& mesh() const { return mesh_; }

 private:
  struct Impl;
  const IndexedMesh& mesh_;
  std::unique_ptr<Impl> impl_;
};

/// How the surface is coloured before shading, first rule that applies:
/// 1. `face_class[f]` > 0: palette[face_class[f] - 1] (defects, filled faces);
/// 2. `pixel_base`: one colour per pixel (heat maps);
/// 3. the mesh's vertex colours interpolated at the hit, when `vertex_colours`;
/// 4. `base`.
struct Paint {
  Rgb base{205, 200, 190};
  bool vertex_colours = true;
  const std::vector<uint8_t>* face_class = nullptr;
  std::vector<Rgb> palette;
  const std::vector<Rgb>* pixel_base = nullptr;
  Rgb background{255, 255, 255};
  double ambient = 0.3;  // share of the light that reaches surfaces facing away from the lamp
};

/// The shaded picture of the hits.
Image shade(const Hits& hits, const IndexedMesh& mesh, const View& view, const Paint& paint);

/// Per pixel, the light factor shade() applies with this ambient (NaN for the background): kept
/// instead of the mesh when a picture's colours come later (heat maps).
std::vector<float> pixel_light(const Hits& hits, const IndexedMesh& mesh, const View& view, double ambient);

/// A colour channel times a light factor, as shade() applies it.
uint8_t lit(uint8_t channel, float light);

/// Every hit pixel's point on the surface, xyz in double, computed from the face's corners and the
/// barycentric coordinates (so it lies on the face to double precision); misses are left out.
/// `pixel_of[i]` is the pixel of point i.
std::vector<double> hit_points(const Hits& hits, const IndexedMesh& mesh, std::vector<uint32_t>* pixel_of);

/// Draws the mesh edges (vertex index pairs) as 2-pixel lines where they are not hidden behind the
/// surface (a line point is hidden when the surface at its pixel is nearer by more than two pixels).
void draw_edges(Image& image, const Hits& hits, const View& view, const IndexedMesh& mesh,
                const std::vector<std::pair<uint32_t, uint32_t>>& edges, Rgb colour);

/// A ring (draw_marker) around every listed face seen in the picture, skipping faces within 16
/// pixels of a ring already drawn: a few faces among millions are found at a glance.
void draw_face_rings(Image& image, const Hits& hits, const View& view, const IndexedMesh& mesh,
                     const std::vector<uint32_t>& faces, Rgb colour);

/// A ring around pixel (x, y), dark outside and `colour` inside, to mark a location.
void draw_marker(Image& image, int x, int y, Rgb colour);

}  // namespace gravifix::report
