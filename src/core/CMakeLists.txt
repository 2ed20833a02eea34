# What every module shares: the exchanged mesh type, the typed errors, the memory helpers.
add_library(gravifix_core
  memory.cpp
  property_block.cpp
)
target_include_directories(gravifix_core PUBLIC ${CMAKE_SOURCE_DIR}/src)
