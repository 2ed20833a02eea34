# Synthetic data for tests, benchmarks and the `sample` command: the scan-like sherd (in core and
# streamed to disk), the defect injector, shuffled and refined variants of a mesh. Not linked into
# the runtime library.
add_library(gravifix_sample
  defect_injector.cpp
  mesh_variants.cpp
  mesh_exports.cpp
  scan_sample.cpp
  streamed_sherd.cpp
)
target_include_directories(gravifix_sample PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_sample PUBLIC gravifix_stream PRIVATE Threads::Threads)
