# libFuzzer harnesses (GRAVIFIX_FUZZ=ON, clang): every library is then built with
# -fsanitize=fuzzer-no-link,address,undefined (top-level CMakeLists.txt), the harnesses link the
# fuzzer's main. scripts/fuzz.sh builds them in build-fuzz/ and runs each for a fixed number of
# inputs from seeds/<harness>/; docs/reliability.md lists them.
set(GRAVIFIX_FUZZ_HARNESSES fuzz_ply_header fuzz_ply_reader fuzz_mapped_ply fuzz_status_string fuzz_clean_simplify
    fuzz_stl_reader fuzz_obj_reader)
foreach(h IN LISTS GRAVIFIX_FUZZ_HARNESSES)
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE gravifix_simplify gravifix_mesh gravifix_stream)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_harnesses DEPENDS ${GRAVIFIX_FUZZ_HARNESSES})
