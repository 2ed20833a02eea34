# Benchmarks (opt-in, not tests). Peers are linked here only, never into the library.
add_executable(bench_read bench_read.cpp)
target_link_libraries(bench_read PRIVATE gravifix_mesh gravifix_stream OpenMeshCore)
target_compile_definitions(bench_read PRIVATE _USE_MATH_DEFINES)
