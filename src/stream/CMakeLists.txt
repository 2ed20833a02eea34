add_library(gravifix_stream
  ply_header.cpp
  ply_reader.cpp
  ply_writer.cpp
  mapped_file.cpp
  input_watch.cpp
  mapped_ply.cpp
  mesh_formats.cpp
  stl_input.cpp
  obj_input.cpp
)
target_include_directories(gravifix_stream PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gravifix_stream PUBLIC gravifix_core Boost::boost PRIVATE TBB::tbb)
