# Included last (after the Python module): every install rule and variable is known here.
# Debian package: `cpack -G DEB` in the build folder. The runtime dependencies are those of the
# installed binaries, found by dpkg-shlibdeps.
set(CPACK_PACKAGE_NAME gravifix)
set(CPACK_PACKAGE_VENDOR "gravifix")
set(CPACK_PACKAGE_CONTACT "gravifix maintainers <gravifix@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "clean and simplify 3D scans of archaeological fragments (PLY)")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
if(GRAVIFIX_PYTHON)
  # The module is built for one interpreter's ABI (python/CMakeLists.txt); numpy is imported when
  # arrays are used. Added to what dpkg-shlibdeps finds.
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "${GRAVIFIX_PYTHON_DEPENDS}")
endif()
include(CPack)
