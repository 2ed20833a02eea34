# Benchmarks (opt-in, not tests). Peers are linked here only, never into the library.
add_executable(bench_read bench_read.cpp)
target_link_libraries(bench_read PRIVATE gravifix_sample gravifix_mesh gravifix_stream OpenMeshCore)
target_compile_definitions(bench_read PRIVATE _USE_MATH_DEFINES)
# OpenMesh's own headers trip g++ 12's -Wmaybe-uninitialized (Property.hh); not our code.
target_compile_options(bench_read PRIVATE -Wno-maybe-uninitialized)

add_executable(bench_clean bench_clean.cpp)
target_link_libraries(bench_clean PRIVATE gravifix_sample gravifix_mesh gravifix_stream)

find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_executable(bench_intersections bench_intersections.cpp)
  target_link_libraries(bench_intersections PRIVATE gravifix_sample gravifix_mesh gravifix_stream CGAL::CGAL TBB::tbb)
  target_compile_definitions(bench_intersections PRIVATE CGAL_LINKED_WITH_TBB)
endif()

find_package(meshoptimizer QUIET)
if(meshoptimizer_FOUND AND TARGET gravifix_simplify)
  add_executable(bench_simplify bench_simplify.cpp)
  target_link_libraries(bench_simplify PRIVATE gravifix_sample gravifix_simplify gravifix_mesh gravifix_stream OpenMeshCore
                        OpenMeshTools meshoptimizer::meshoptimizer)
  target_compile_definitions(bench_simplify PRIVATE _USE_MATH_DEFINES)
  target_compile_options(bench_simplify PRIVATE -Wno-maybe-uninitialized)
  # CGAL's Lindstrom-Turk as a peer (--peer cgal), in its own object (CGAL's headers compile slowly).
  if(CGAL_FOUND)
    target_sources(bench_simplify PRIVATE cgal_lt_simplify.cpp)
    target_link_libraries(bench_simplify PRIVATE CGAL::CGAL)
    target_compile_definitions(bench_simplify PRIVATE GRAVIFIX_BENCH_CGAL)
  endif()
endif()

# Streams a scan-like PLY of any size straight to disk (src/sample/streamed_sherd), for the scale runs.
add_executable(gen_scan gen_scan.cpp)
target_link_libraries(gen_scan PRIVATE gravifix_sample gravifix_stream)

# The in-core reference of bench/run_scale.sh: OpenMesh read_mesh + Decimater, no cleaning.
add_executable(ref_openmesh ref_openmesh.cpp)
target_link_libraries(ref_openmesh PRIVATE OpenMeshCore OpenMeshTools)
target_compile_definitions(ref_openmesh PRIVATE _USE_MATH_DEFINES)
target_compile_options(ref_openmesh PRIVATE -Wno-maybe-uninitialized)

# What the first touch of fresh memory costs here (docs/benchmarks.md, the simplify section).
add_executable(first_touch first_touch.cpp)

# Where a level's simplification error sits (bench/simplify_probe.cpp).
if(meshoptimizer_FOUND AND TARGET gravifix_simplify)
  add_executable(simplify_probe simplify_probe.cpp)
  target_link_libraries(simplify_probe PRIVATE gravifix_sample gravifix_simplify gravifix_mesh gravifix_stream meshoptimizer::meshoptimizer)
endif()

# Thin plates with and without the intersection guard (bench/thin_plates.cpp).
add_executable(thin_plates thin_plates.cpp)
target_link_libraries(thin_plates PRIVATE gravifix_sample gravifix_pipeline gravifix_simplify gravifix_mesh gravifix_stream)

# Shuffled copies and noisy refinements of a PLY: inputs in an order the project did not make.
add_executable(mesh_variants mesh_variants.cpp)
target_link_libraries(mesh_variants PRIVATE gravifix_sample gravifix_stream)

# The public simplify call, against which the Python module's is timed (bench/python_simplify.sh).
add_executable(bench_api_simplify bench_api_simplify.cpp)
target_link_libraries(bench_api_simplify PRIVATE gravifix::gravifix)
# The report's renderer: one 1024x768 picture of a 1M-vertex level (docs/benchmarks.md).
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE gravifix_sample gravifix_report gravifix_mesh gravifix_stream)

# STL and OBJ reading against PLY, and the OBJ reader libraries measured before choosing
# (bench/format_read.cpp, docs/formats.md).
find_package(tinyobjloader QUIET)
find_package(assimp QUIET)
if(tinyobjloader_FOUND AND assimp_FOUND)
  add_executable(format_read format_read.cpp)
  target_link_libraries(format_read PRIVATE gravifix_sample gravifix_stream tinyobjloader::tinyobjloader assimp::assimp)
endif()

# A copy of a scan with normals and two scalar fields, for bench/attributes_run.sh.
add_executable(add_vertex_fields add_vertex_fields.cpp)
target_link_libraries(add_vertex_fields PRIVATE gravifix_mesh gravifix_stream)
