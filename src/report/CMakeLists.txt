# Pictures and pages of a run and of a batch: Embree ray casting, libpng, HTML.
find_package(PNG QUIET)
if(NOT PNG_FOUND)
  message(FATAL_ERROR "gravifix: dependency PNG not found. Install the Debian package 'libpng-dev' "
                      "(scripts/install-deps.sh installs every dependency).")
endif()
find_package(nlohmann_json 3 QUIET)
if(NOT nlohmann_json_FOUND)
  message(FATAL_ERROR "gravifix: dependency nlohmann_json not found. Install the Debian package "
                      "'nlohmann-json3-dev' (scripts/install-deps.sh installs every dependency).")
endif()
add_library(gravifix_report
  batch_report.cpp
  colour_map.cpp
  heat_map.cpp
  mesh_marks.cpp
  png_file.cpp
  render.cpp
  run_log.cpp
  run_report.cpp
  streamed_distance.cpp
  svg_charts.cpp
  views.cpp
)
target_include_directories(gravifix_report PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_report PUBLIC gravifix_mesh gravifix_stream PRIVATE embree TBB::tbb PNG::PNG nlohmann_json::nlohmann_json)
