# One Catch2 binary for the fast suite; test files mirror the source files they test.
file(GLOB GRAVIFIX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(gravifix_tests main.cpp defect_injector.cpp ${GRAVIFIX_TEST_SOURCES})
target_link_libraries(gravifix_tests PRIVATE gravifix_pipeline gravifix_mesh gravifix_simplify gravifix_stream Catch2::Catch2 TBB::tbb)
target_compile_definitions(gravifix_tests PRIVATE
  GRAVIFIX_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  GRAVIFIX_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
  GRAVIFIX_BINARY="$<TARGET_FILE:gravifix>")
add_dependencies(gravifix_tests gravifix)

# CGAL is a test-only oracle for the exact intersection decision: required when tests are built,
# so a CI machine without it fails at configure time instead of silently skipping the oracle.
gravifix_require(CGAL "libcgal-dev")
add_executable(gravifix_oracle_tests main.cpp oracle/test_intersection_oracle.cpp)
target_link_libraries(gravifix_oracle_tests PRIVATE gravifix_mesh gravifix_stream Catch2::Catch2 CGAL::CGAL)
add_test(NAME oracle COMMAND gravifix_oracle_tests)
add_test(NAME unit COMMAND gravifix_tests)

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
