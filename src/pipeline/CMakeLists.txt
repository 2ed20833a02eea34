# The whole pipeline: partition, per-cluster clean and pre-simplification, stitching,
# the global QEM pass and the levels. Depends on every other library; the CLI stays thin.
add_library(gravifix_pipeline
  run_pipeline.cpp
  run_plan.cpp
  partition_stage.cpp
  cluster_stage.cpp
  band_stage.cpp
  stitch_stage.cpp
  verify_stage.cpp
  simplify_stage.cpp
  levels_stage.cpp
  run_report.cpp
  levels.cpp
  kd_cells.cpp
  chunk_store.cpp
  partition.cpp
  component_join.cpp
  local_mesh.cpp
  verify_output.cpp
  level_error.cpp
  parked_mesh.cpp
  piecewise_simplify.cpp
  locked_fans.cpp
  test_pause.cpp
  run_lock.cpp
  face_attribute_table.cpp
)
target_include_directories(gravifix_pipeline PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_pipeline PUBLIC gravifix_simplify gravifix_mesh gravifix_stream PRIVATE TBB::tbb)
