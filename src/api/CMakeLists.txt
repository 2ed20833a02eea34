# The public library (include/gravifix): a thin facade over the internal static libraries, built
# as one shared library, libgravifix.so, that carries them inside (their symbols hidden), so a
# consumer needs only the public headers and this one file. Exported as gravifix::gravifix.
add_library(gravifix_api SHARED
  convert.cpp
  mesh.cpp
  io.cpp
  diagnose.cpp
  clean.cpp
  simplify.cpp
  run.cpp
  compare.cpp
  version.cpp
)
add_library(gravifix::gravifix ALIAS gravifix_api)
target_include_directories(gravifix_api PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/src/cli/generated)
target_compile_features(gravifix_api PUBLIC cxx_std_20)  # the headers use designated initializers
target_link_libraries(gravifix_api PRIVATE gravifix_pipeline gravifix_simplify gravifix_mesh gravifix_stream TBB::tbb)
# The internal libraries' symbols stay inside (no clash with a consumer's own Boost or TBB
# users, and calls within the library bind locally).
target_link_options(gravifix_api PRIVATE "LINKER:--exclude-libs,ALL")
set_target_properties(gravifix_api PROPERTIES
  OUTPUT_NAME gravifix
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME gravifix)
add_dependencies(gravifix_api gravifix_git_revision)
# A shared library carries the internal static libraries' code: it must be position independent.
# Without semantic interposition the code is the same as the executables' (-fPIE) code.
set_target_properties(gravifix_api gravifix_pipeline gravifix_simplify gravifix_mesh gravifix_stream gravifix_core
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)
foreach(t gravifix_api gravifix_pipeline gravifix_simplify gravifix_mesh gravifix_stream gravifix_core)
  target_compile_options(${t} PRIVATE -fno-semantic-interposition)
endforeach()
