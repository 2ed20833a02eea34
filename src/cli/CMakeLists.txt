# The command line only: each command parses its arguments (args.hpp) and calls a library.
add_executable(gravifix
  main.cpp
  args.cpp
  values.cpp
  help_text.cpp
  diagnose_command.cpp
  sample_command.cpp
  clean_command.cpp
  compare_command.cpp
  simplify_command.cpp
  run_command.cpp
  batch_command.cpp
  merge_command.cpp
  report_format.cpp
  report_command.cpp
)
target_link_libraries(gravifix PRIVATE gravifix_batch gravifix_sample gravifix_report gravifix_pipeline gravifix_simplify gravifix_mesh gravifix_stream
                      embree TBB::tbb Boost::boost)
set_target_properties(gravifix PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# `gravifix --version` names the git revision it was built from: regenerated at every build.
set(GRAVIFIX_REVISION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/git_revision.hpp)
add_custom_target(gravifix_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${GRAVIFIX_REVISION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${GRAVIFIX_REVISION_HEADER}
  COMMENT "git revision for gravifix --version")
add_dependencies(gravifix gravifix_git_revision)
target_include_directories(gravifix PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
