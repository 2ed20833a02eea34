# The batch machinery: the models of a folder, a pool of child processes (`gravifix diagnose`,
# `gravifix run`) within a memory budget, the per-model records, the CSV and JSON summaries, the
# shard plan and the merge of shard summaries. Above the pipeline and the report (it reads
# run_memory_floor and the run lock, writes the batch page); below the CLI, which only parses.
add_library(gravifix_batch
  batch.cpp
  child.cpp
  csv.cpp
  hash.cpp
  merge.cpp
  models.cpp
  options.cpp
  plan.cpp
  plan_report.cpp
  progress.cpp
  row.cpp
  runner.cpp
)
target_include_directories(gravifix_batch PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_batch PUBLIC gravifix_report gravifix_pipeline gravifix_mesh gravifix_stream)
