# A consumer of the installed gravifix: cmake -S examples -B ... -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(gravifix_example LANGUAGES CXX)
find_package(gravifix 0.1 CONFIG REQUIRED)
add_executable(clean_and_simplify clean_and_simplify.cpp)
target_compile_features(clean_and_simplify PRIVATE cxx_std_20)
target_link_libraries(clean_and_simplify PRIVATE gravifix::gravifix)
