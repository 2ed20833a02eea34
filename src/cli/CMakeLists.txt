add_executable(gravifix
  main.cpp
  diagnose_command.cpp
  clean_command.cpp
  compare_command.cpp
  simplify_command.cpp
  run_command.cpp
  batch_command.cpp
  batch_child.cpp
  batch_csv.cpp
  batch_hash.cpp
  batch_models.cpp
  batch_options.cpp
  batch_plan.cpp
  batch_plan_command.cpp
  batch_progress.cpp
  batch_row.cpp
  batch_runner.cpp
  merge_command.cpp
  report_format.cpp
  report_command.cpp
)
target_link_libraries(gravifix PRIVATE gravifix_report gravifix_pipeline gravifix_simplify gravifix_mesh gravifix_stream)
set_target_properties(gravifix PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
