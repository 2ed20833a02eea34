# CMake generated Testfile for 
# Source directory: /work/main/tests
# Build directory: /work/main/build-exact/tests
# 
# This file includes the relevant testing commands required for 
# testing this directory and lists subdirectories to be tested as well.
add_test([=[oracle]=] "/work/main/build-exact/tests/gravifix_oracle_tests")
set_tests_properties([=[oracle]=] PROPERTIES  _BACKTRACE_TRIPLES "/work/main/tests/CMakeLists.txt;16;add_test;/work/main/tests/CMakeLists.txt;0;")
add_test([=[unit]=] "/work/main/build-exact/tests/gravifix_tests")
set_tests_properties([=[unit]=] PROPERTIES  _BACKTRACE_TRIPLES "/work/main/tests/CMakeLists.txt;20;add_test;/work/main/tests/CMakeLists.txt;0;")
