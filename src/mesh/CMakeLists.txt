add_library(gravifix_mesh
  clean.cpp
  clean_file.cpp
  clean_loop.cpp
  clean_report.cpp
  clean_stages.cpp
  diagnose.cpp
  diagnose_file.cpp
  distance_heatmap.cpp
  edge_map.cpp
  embree_device.cpp
  exact_predicates.cpp
  hole_fill.cpp
  patch_refine.cpp
  triangle_intersection.cpp
  self_intersections.cpp
  spatial_order.cpp
  surface_distance.cpp
  status_string.cpp
  vertex_extent.cpp
  vertex_normals.cpp
)
target_include_directories(gravifix_mesh PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_mesh PUBLIC gravifix_stream PRIVATE embree TBB::tbb)
