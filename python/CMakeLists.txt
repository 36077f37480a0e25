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
  # $ORIGIN: the copy inside the Blender add-on finds the libraries packed beside it.
  BUILD_RPATH "\$ORIGIN")
target_link_libraries(asperity_python PRIVATE asperity asperity_exporters)
target_compile_definitions(asperity_python PRIVATE ASPERITY_VERSION="${PROJECT_VERSION}")
# The type stubs beside the module, for editors and help().
configure_file(asperity.pyi ${CMAKE_CURRENT_BINARY_DIR}/asperity.pyi COPYONLY)

# Debian's interpreter looks in /usr/local/lib/python3.X/dist-packages.
set(ASPERITY_PYTHON_DIR
  ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
  CACHE PATH "where cmake --install puts the Python module (relative to the prefix)")
# Installed, it finds the libraries relative to itself, under any prefix.
file(RELATIVE_PATH _to_libdir /${ASPERITY_PYTHON_DIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(asperity_python PROPERTIES INSTALL_RPATH "\$ORIGIN/${_to_libdir}")
install(TARGETS asperity_python LIBRARY DESTINATION ${ASPERITY_PYTHON_DIR})
install(FILES asperity.pyi DESTINATION ${ASPERITY_PYTHON_DIR})

# The Blender add-on (python/blender_addon): a zip that Blender 3.4 installs (Edit >
# Preferences > Add-ons > Install), holding the add-on, this module and the two libraries.
set(ASPERITY_ADDON_STAGE ${CMAKE_CURRENT_BINARY_DIR}/addon)
set(ASPERITY_ADDON_ZIP ${CMAKE_CURRENT_BINARY_DIR}/asperity_blender.zip CACHE INTERNAL "")
add_custom_command(OUTPUT ${ASPERITY_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${ASPERITY_ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ASPERITY_ADDON_STAGE}/asperity_blender
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/blender_addon/asperity_blender/__init__.py
          $<TARGET_FILE:asperity_python> ${CMAKE_CURRENT_SOURCE_DIR}/asperity.pyi
          ${ASPERITY_ADDON_STAGE}/asperity_blender/
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:asperity> ${ASPERITY_ADDON_STAGE}/asperity_blender/$<TARGET_SONAME_FILE_NAME:asperity>
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:asperity_exporters> ${ASPERITY_ADDON_STAGE}/asperity_blender/$<TARGET_SONAME_FILE_NAME:asperity_exporters>
  COMMAND ${CMAKE_COMMAND} -E rm -f ${ASPERITY_ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E chdir ${ASPERITY_ADDON_STAGE} ${CMAKE_COMMAND} -E tar cf ${ASPERITY_ADDON_ZIP} --format=zip asperity_blender
  DEPENDS asperity_python asperity asperity_exporters asperity.pyi
          ${CMAKE_CURRENT_SOURCE_DIR}/blender_addon/asperity_blender/__init__.py
  COMMENT "the Blender add-on asperity_blender.zip")
add_custom_target(asperity_blender_addon ALL DEPENDS ${ASPERITY_ADDON_ZIP})
install(FILES ${ASPERITY_ADDON_ZIP} DESTINATION ${CMAKE_INSTALL_DATADIR}/asperity)
