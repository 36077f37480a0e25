# libasperity_exporters: the field as POV-Ray scenes, OpenVDB volumes and mesh files, and running POV-Ray
# and Blender on them. Above libasperity (which knows nothing of them); OpenVDB and Assimp stay private.
find_package(OpenVDB REQUIRED)
find_package(assimp REQUIRED)
add_library(asperity_exporters SHARED
  povray/sdl.cpp
  povray/pov_writer.cpp
  povray/pov_primitives.cpp
  povray/pov_runner.cpp
  povray/df3.cpp
  vdb/vdb_writer.cpp
  blender/blender_export.cpp
  mesh_formats/mesh_writer.cpp
)
add_library(asperity::exporters ALIAS asperity_exporters)
set_target_properties(asperity_exporters PROPERTIES OUTPUT_NAME asperity_exporters VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
target_link_libraries(asperity_exporters PUBLIC asperity PRIVATE OpenVDB::openvdb assimp::assimp nlohmann_json::nlohmann_json)

# The Blender script ships inside the library (exporters/blender/render.py → a header).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/blender/render.py ASPERITY_BLENDER_SCRIPT)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/blender/render_script.h.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/blender/render_script.h @ONLY)
target_include_directories(asperity_exporters PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blender/render.py)

install(TARGETS asperity_exporters EXPORT asperityTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/asperity
  FILES_MATCHING PATTERN "*.h")
