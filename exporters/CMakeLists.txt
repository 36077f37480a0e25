# The exporters are part of libasperity: one library, one way in.
find_package(OpenVDB REQUIRED)
target_sources(asperity PRIVATE process.cpp povray/pov_writer.cpp povray/pov_primitives.cpp povray/pov_runner.cpp povray/df3.cpp vdb/vdb_writer.cpp)
target_link_libraries(asperity PRIVATE OpenVDB::openvdb nlohmann_json::nlohmann_json)
target_include_directories(asperity PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/asperity
  FILES_MATCHING PATTERN "*.h")

# The Blender script ships inside the library (exporters/blender/render.py → a header).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/blender/render.py ASPERITY_BLENDER_SCRIPT)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/blender/render_script.h.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/blender/render_script.h @ONLY)
target_include_directories(asperity PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_sources(asperity PRIVATE blender/blender_export.cpp)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blender/render.py)
