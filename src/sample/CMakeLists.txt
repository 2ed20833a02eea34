# Generated and transformed inputs for tests and benchmarks; not linked into the runtime library.
add_library(gravifix_sample
  mesh_variants.cpp
  mesh_exports.cpp
)
target_include_directories(gravifix_sample PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_sample PUBLIC gravifix_stream)
