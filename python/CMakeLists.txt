# The `asperity` Python module (pybind11). Built against Debian's Python 3 (/usr/bin/python3),
# the one Blender runs on, so that one extension serves both; importable from the build tree
# (PYTHONPATH=<build>/python) and installed into that Python's site-packages.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# The interpreter the tests run the module under (tests/CMakeLists.txt).
set(ASPERITY_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "")

pybind11_add_module(asperity_python module.cpp)
set_target_properties(asperity_python PROPERTIES
  OUTPUT_NAME asperity
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  INSTALL_RPATH ${CMAKE_INSTALL_FULL_LIBDIR})
target_link_libraries(asperity_python PRIVATE asperity asperity_exporters)
target_compile_definitions(asperity_python PRIVATE ASPERITY_VERSION="${PROJECT_VERSION}")
# The type stubs beside the module, for editors and help().
configure_file(asperity.pyi ${CMAKE_CURRENT_BINARY_DIR}/asperity.pyi COPYONLY)

# Debian's interpreter looks in /usr/local/lib/python3.X/dist-packages.
set(ASPERITY_PYTHON_DIR
  ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
  CACHE PATH "where cmake --install puts the Python module (relative to the prefix)")
install(TARGETS asperity_python LIBRARY DESTINATION ${ASPERITY_PYTHON_DIR})
install(FILES asperity.pyi DESTINATION ${ASPERITY_PYTHON_DIR})
