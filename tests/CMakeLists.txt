# One Catch2 binary for the fast suite; test files mirror the source files they test.
file(GLOB GRAVIFIX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(gravifix_tests main.cpp defect_injector.cpp ${GRAVIFIX_TEST_SOURCES})
target_link_libraries(gravifix_tests PRIVATE gravifix_report gravifix_pipeline gravifix_mesh gravifix_simplify gravifix_stream Catch2::Catch2 TBB::tbb)
target_compile_definitions(gravifix_tests PRIVATE
  GRAVIFIX_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  GRAVIFIX_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
  GRAVIFIX_BINARY="$<TARGET_FILE:gravifix>")
add_dependencies(gravifix_tests gravifix)

# CGAL is a test-only oracle for the exact intersection decision.
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_executable(gravifix_oracle_tests main.cpp oracle/test_intersection_oracle.cpp)
  target_link_libraries(gravifix_oracle_tests PRIVATE gravifix_mesh gravifix_stream Catch2::Catch2 CGAL::CGAL)
  add_test(NAME oracle COMMAND gravifix_oracle_tests)
else()
  message(WARNING "CGAL (libcgal-dev) not found: the exact-oracle tests are not built")
endif()
add_test(NAME unit COMMAND gravifix_tests)
# The report pages in headless Chromium (issue 21); needs Debian's chromium and python3.
add_test(NAME browser COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/browser_test.sh $<TARGET_FILE:gravifix>
                              ${CMAKE_CURRENT_BINARY_DIR}/browser_test)
