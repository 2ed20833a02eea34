#pragma once
// Orthographic views of a model from its principal axes: the two faces of a sherd (looking along
// its thinnest axis, from either side) and one edge-on view (along the middle axis, so the length
// runs across the picture and the thickness up it). Every picture of one model uses the same views.
#include <array>
#include <string>
#include <vector>

#include "core/indexed_mesh.hpp"

namespace gravifix::report {

using Vec3 = std::array<double, 3>;

/// An orthographic camera: rays leave the plane through `center` spanned by `right` and `up`
/// along `direction` (unit vectors, right-handed: right x up = -direction). The picture covers
/// [-half_width, half_width] x [-half_height, half_height] of that plane. The light comes from the
/// viewer's side, `light` (unit vector from the surface towards the light).
struct View {
  std::string name;  // "front", "back", "edge"
  Vec3 center{}, direction{0, 0, -1}, right{1, 0, 0}, up{0, 1, 0}, light{0, 0, 1};
  double half_width = 1, half_height = 1;
};

/// The model's principal axes (eigenvectors of the covariance of its surface vertices, largest
/// spread first; each sign chosen so its largest component is positive) and their centroid.
struct PrincipalAxes {
  Vec3 centroid{};
  std::array<Vec3, 3> axes{};
};
PrincipalAxes principal_axes(const IndexedMesh& mesh);

/// The three views of `mesh` framed for a width x height picture, with a 5 % margin.
std::vector<View> principal_views(const IndexedMesh& mesh, int width, int height);

/// The view as JSON (to repeat a render).
std::string view_json(const View& view);

}  // namespace gravifix::report
