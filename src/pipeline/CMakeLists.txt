# The whole pipeline: partition, per-cluster clean and pre-simplification, stitching,
# the global QEM pass and the levels. Depends on every other library; the CLI stays thin.
add_library(gravifix_pipeline
  levels.cpp
  run_pipeline.cpp
  kd_cells.cpp
  chunk_store.cpp
  partition.cpp
  component_join.cpp
  cluster_stage.cpp
  stitch_stage.cpp
  verify_output.cpp
  level_error.cpp
  stage_peak.cpp
  parked_mesh.cpp
  piecewise_simplify.cpp
  test_pause.cpp
  run_lock.cpp
)
target_include_directories(gravifix_pipeline PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_pipeline PUBLIC gravifix_simplify gravifix_mesh gravifix_stream PRIVATE TBB::tbb)
