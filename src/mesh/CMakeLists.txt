add_library(gravifix_mesh
  diagnose.cpp
  diagnose_file.cpp
  exact_predicates.cpp
  hole_fill.cpp
  triangle_intersection.cpp
  self_intersections.cpp
  scan_sample.cpp
)
target_include_directories(gravifix_mesh PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_mesh PUBLIC gravifix_stream PRIVATE embree TBB::tbb)
