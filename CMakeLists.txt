cmake_minimum_required(VERSION 3.22)
project(gravifix VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(GRAVIFIX_WERROR "Treat warnings as errors" OFF)
option(GRAVIFIX_BUILD_TESTS "Build the Catch2 tests" ON)
option(GRAVIFIX_BUILD_BENCH "Build the benchmarks (links OpenMesh, CGAL, meshoptimizer as peers)" OFF)
option(GRAVIFIX_PYTHON "Build the Python module gravifix (pybind11)" OFF)

add_compile_options(-Wall -Wextra -Wshadow)
if(GRAVIFIX_WERROR)
  add_compile_options(-Werror)
endif()

# ---- sanitizers and fuzzing (docs/reliability.md) ------------------------------------------------
# GRAVIFIX_SANITIZE: everything built with AddressSanitizer + UndefinedBehaviorSanitizer, any UB
# report fatal (CI: build-asan/, Debug so the asserts run too). GRAVIFIX_FUZZ (clang only): the
# same plus libFuzzer coverage, and the harnesses of tests/fuzz (CI: build-fuzz/).
option(GRAVIFIX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRAVIFIX_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; implies GRAVIFIX_SANITIZE)" OFF)
if(GRAVIFIX_SANITIZE OR GRAVIFIX_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRAVIFIX_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# ---- end of sanitizers and fuzzing --------------------------------------------------------------

# Each dependency says which Debian package brings it, so a missing one is obvious.
macro(gravifix_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "gravifix: dependency ${pkg} not found. Install the Debian package '${debian}' "
                        "(scripts/install-deps.sh installs every dependency).")
  endif()
endmacro()

gravifix_require(Boost "libboost-dev libboost-iostreams-dev" 1.74 COMPONENTS iostreams)
gravifix_require(TBB "libtbb-dev")
gravifix_require(embree "libembree-dev" 3)
find_package(Threads REQUIRED)

add_subdirectory(src/core)
add_subdirectory(src/stream)
add_subdirectory(src/mesh)
add_subdirectory(src/simplify)
add_subdirectory(src/pipeline)
add_subdirectory(src/sample)
add_subdirectory(src/report)
add_subdirectory(src/batch)
add_subdirectory(src/cli)
# The public library (include/gravifix), its installation, package and Python module.
include(GNUInstallDirs)
add_subdirectory(src/api)
include(cmake/install.cmake)

if(GRAVIFIX_BUILD_TESTS)
  gravifix_require(Catch2 "catch2" 2)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAVIFIX_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/package.cmake)
if(GRAVIFIX_BUILD_BENCH)
  # The peers are needed by the benchmarks only: the default build needs none of them.
  gravifix_require(OpenMesh "libopenmesh-dev")
  add_subdirectory(bench)
endif()
if(GRAVIFIX_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
