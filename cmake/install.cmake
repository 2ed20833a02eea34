# What `cmake --install` puts into the prefix: libgravifix.so and its public headers, the
# gravifix executable, its man page, the CMake package (gravifixConfig.cmake + version file), and
# with GRAVIFIX_PYTHON the Python module (python/CMakeLists.txt). The Debian package made from
# it: cmake/package.cmake.
include(CMakePackageConfigHelpers)

install(TARGETS gravifix RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS gravifix_api EXPORT gravifixTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/gravifix DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(GRAVIFIX_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/gravifix)
install(EXPORT gravifixTargets NAMESPACE gravifix:: DESTINATION ${GRAVIFIX_CMAKE_DIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/gravifixConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/gravifixConfig.cmake INSTALL_DESTINATION ${GRAVIFIX_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/gravifixConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/gravifixConfig.cmake ${CMAKE_BINARY_DIR}/gravifixConfigVersion.cmake
        DESTINATION ${GRAVIFIX_CMAKE_DIR})

# The man page is generated from `gravifix --help`, `--version` and `help COMMAND` (Debian's
# help2man), so it says what the binary says.
find_program(HELP2MAN help2man)
if(NOT HELP2MAN)
  message(FATAL_ERROR "gravifix: help2man not found (it makes the man page). Install the Debian package "
                      "'help2man' (scripts/install-deps.sh installs every dependency).")
endif()
set(GRAVIFIX_MAN_PAGE ${CMAKE_BINARY_DIR}/gravifix.1)
set(GRAVIFIX_MAN_COMMANDS ${CMAKE_BINARY_DIR}/gravifix-commands.h2m)
add_custom_command(OUTPUT ${GRAVIFIX_MAN_PAGE}
  COMMAND ${CMAKE_COMMAND} -DGRAVIFIX=$<TARGET_FILE:gravifix> -DOUT=${GRAVIFIX_MAN_COMMANDS}
          -P ${CMAKE_SOURCE_DIR}/cmake/man_commands.cmake
  COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1 --include=${GRAVIFIX_MAN_COMMANDS}
          --name="clean and simplify 3D scans of archaeological fragments" --output=${GRAVIFIX_MAN_PAGE}
          $<TARGET_FILE:gravifix>
  DEPENDS gravifix ${CMAKE_SOURCE_DIR}/cmake/man_commands.cmake
  COMMENT "man page gravifix.1 from gravifix --help and gravifix help COMMAND")
add_custom_target(gravifix_man ALL DEPENDS ${GRAVIFIX_MAN_PAGE})
install(FILES ${GRAVIFIX_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
