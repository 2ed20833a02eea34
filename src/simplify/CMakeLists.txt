# QEM simplification: half-edge collapse to nested levels that keep original vertices.
add_library(gravifix_simplify
  guarded_simplify.cpp
  intersection_guard.cpp
  qem_simplify.cpp
  seam_locks.cpp
)
target_include_directories(gravifix_simplify PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_simplify PUBLIC gravifix_mesh PRIVATE TBB::tbb)
