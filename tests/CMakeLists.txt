# One Catch2 binary for the fast suite; test files mirror the source files they test.
file(GLOB GRAVIFIX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(gravifix_tests main.cpp ${GRAVIFIX_TEST_SOURCES})
target_link_libraries(gravifix_tests PRIVATE gravifix_batch gravifix_report gravifix_sample gravifix_pipeline gravifix_mesh gravifix_simplify gravifix_stream Catch2::Catch2 TBB::tbb)
target_compile_definitions(gravifix_tests PRIVATE
  GRAVIFIX_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  GRAVIFIX_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
  GRAVIFIX_BINARY="$<TARGET_FILE:gravifix>")
add_dependencies(gravifix_tests gravifix)
# Preloaded into a child `gravifix` to make its input's pages unreadable (EIO) from an offset.
add_library(gravifix_eio_shim MODULE shim/eio_input.cpp)
# Never instrumented (a sanitized build's flags are directory-wide): preloaded into a sanitized
# child it would otherwise drag its own sanitizer runtime in ahead of the child's.
set_property(TARGET gravifix_eio_shim PROPERTY COMPILE_OPTIONS "")
set_property(TARGET gravifix_eio_shim PROPERTY LINK_OPTIONS "")
target_link_libraries(gravifix_eio_shim PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(gravifix_tests PRIVATE GRAVIFIX_EIO_SHIM="$<TARGET_FILE:gravifix_eio_shim>")
add_dependencies(gravifix_tests gravifix_eio_shim)

# CGAL is a test-only oracle for the exact intersection decision: required, so a machine without
# libcgal-dev fails to configure instead of passing with the oracle left out.
gravifix_require(CGAL "libcgal-dev")
add_executable(gravifix_oracle_tests main.cpp oracle/test_intersection_oracle.cpp)
target_link_libraries(gravifix_oracle_tests PRIVATE gravifix_mesh gravifix_stream Catch2::Catch2 CGAL::CGAL)
add_test(NAME oracle COMMAND gravifix_oracle_tests -w NoTests)

# ---- the unit suite as one ctest entry per tag ---------------------------------------------------
# Each test case runs in the entry of the first tag of this list it carries (so none runs twice),
# heaviest first so that `ctest -j2` starts them early. `-w NoTests` fails an entry that matches
# nothing (a tag renamed away), and `unit.untagged` fails when a test case carries none of these
# tags (Catch2 v2's --list-test-names-only exits with the number of test cases it lists). A new
# tag is added here; an entry of its own when it is heavy, else it may share one with a near tag.
set(GRAVIFIX_TEST_TAGS
  batch run real clean determinism simplify reliability cli compare diagnose intersection exact holefill refine
  injector sample status ply formats render batch_plan batch_shards attributes)
set(_excluded "")
foreach(tag IN LISTS GRAVIFIX_TEST_TAGS)
  add_test(NAME unit.${tag} COMMAND gravifix_tests -w NoTests "[${tag}]${_excluded}")
  string(APPEND _excluded "~[${tag}]")
endforeach()
# Hidden test cases ("[.]", run by hand) are left out, as Catch2 leaves them out of every run.
add_test(NAME unit.untagged COMMAND gravifix_tests --list-test-names-only "${_excluded}~[.]")
# ---- end of the per-tag entries -------------------------------------------------------------------

# The Slurm job scripts (scripts/slurm/) on a real one-node Slurm that the test starts and stops
# itself; it fails, saying so, where Slurm cannot start (root, slurmctld/slurmd/munge needed).
add_test(NAME slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_batch.sh $<TARGET_FILE:gravifix>
         ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/../shared/data)
set_tests_properties(slurm PROPERTIES TIMEOUT 600)

# The public API (include/gravifix) through libgravifix.so only, as a consumer links it.
add_executable(gravifix_api_tests main.cpp api/test_api.cpp)
target_link_libraries(gravifix_api_tests PRIVATE gravifix::gravifix Catch2::Catch2)
target_compile_definitions(gravifix_api_tests PRIVATE GRAVIFIX_BINARY="$<TARGET_FILE:gravifix>")
add_test(NAME api COMMAND gravifix_api_tests)
# The installed tree (cmake --install into a temporary prefix; examples/ built against it) and
# the Debian package (cpack, dpkg -x, the demo's job from it).
add_test(NAME install_consumer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/install_consumer.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
add_test(NAME deb_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/deb_package.sh ${CMAKE_BINARY_DIR})
add_test(NAME readme_examples COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/readme_examples.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
add_test(NAME cli_help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/cli_help.sh $<TARGET_FILE:gravifix> ${CMAKE_SOURCE_DIR})
# The report pages in headless Chromium; needs Debian's chromium and python3.
add_test(NAME browser COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/browser_test.sh $<TARGET_FILE:gravifix>
                              ${CMAKE_CURRENT_BINARY_DIR}/browser_test)
