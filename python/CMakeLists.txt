# The Python module gravifix (pybind11 from Debian): gravifix/__init__.py over the compiled
# gravifix._gravifix, which links libgravifix.so. Installed into GRAVIFIX_PYTHON_INSTALL_DIR.
# Debian's python3-numpy and python3-pytest belong to the system interpreter: use it when it is
# there, not another python3 that comes first in PATH (pyenv), unless one is given.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python_FOUND)
  message(FATAL_ERROR "gravifix: GRAVIFIX_PYTHON needs Python 3 and its headers: install the Debian packages "
                      "'python3-dev python3-numpy' (scripts/install-deps.sh installs every dependency).")
endif()
gravifix_require(pybind11 "pybind11-dev python3-pybind11" CONFIG)

set(GRAVIFIX_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the gravifix Python package, relative to the prefix (Debian's for /usr)")

pybind11_add_module(_gravifix module.cpp)
target_link_libraries(_gravifix PRIVATE gravifix_api)
# The package in the build tree: build/python/gravifix/{__init__.py,_gravifix*.so}, what the tests import.
set(GRAVIFIX_PY_BUILD_DIR ${CMAKE_BINARY_DIR}/python/gravifix)
set_target_properties(_gravifix PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${GRAVIFIX_PY_BUILD_DIR})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/gravifix/__init__.py ${GRAVIFIX_PY_BUILD_DIR}/__init__.py COPYONLY)
# Installed: the module finds libgravifix.so relative to itself.
file(RELATIVE_PATH GRAVIFIX_PY_TO_LIB /${GRAVIFIX_PYTHON_INSTALL_DIR}/gravifix /${CMAKE_INSTALL_LIBDIR})
set_target_properties(_gravifix PROPERTIES INSTALL_RPATH "$ORIGIN/${GRAVIFIX_PY_TO_LIB}")
install(TARGETS _gravifix LIBRARY DESTINATION ${GRAVIFIX_PYTHON_INSTALL_DIR}/gravifix)
install(FILES gravifix/__init__.py DESTINATION ${GRAVIFIX_PYTHON_INSTALL_DIR}/gravifix)
set(GRAVIFIX_PYTHON_DEPENDS
    "python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}), python3 (<< ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}.99), python3-numpy"
    PARENT_SCOPE)

# The module's tests (python/tests, pytest) against the package in the build tree.
if(GRAVIFIX_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy, pytest" RESULT_VARIABLE no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest)
    message(FATAL_ERROR "gravifix: the Python tests need numpy and pytest for ${Python_EXECUTABLE}: install the "
                        "Debian packages 'python3-numpy python3-pytest' (scripts/install-deps.sh).")
  endif()
  add_test(NAME python COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;GRAVIFIX_BINARY=$<TARGET_FILE:gravifix>;GRAVIFIX_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data")
endif()
