# The exporters are part of libasperity: one library, one way in.
target_sources(asperity PRIVATE povray/pov_writer.cpp povray/pov_runner.cpp povray/df3.cpp)
target_include_directories(asperity PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/asperity
  FILES_MATCHING PATTERN "*.h")
