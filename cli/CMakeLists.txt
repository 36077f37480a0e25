# The asperity command: main.cpp (global flags, dispatch, exit codes) and one file per subcommand.
add_executable(asperity_cli main.cpp common.cpp info.cpp plot.cpp render.cpp export.cpp compare.cpp voxel_study.cpp
               harness.cpp)
set_target_properties(asperity_cli PROPERTIES OUTPUT_NAME asperity
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_include_directories(asperity_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(asperity_cli PRIVATE ASPERITY_VERSION="${PROJECT_VERSION}")
target_link_libraries(asperity_cli PRIVATE asperity_harness CLI11::CLI11 TBB::tbb)
install(TARGETS asperity_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
