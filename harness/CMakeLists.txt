# The comparison harness (jobs, metrics, report) and the asperity command-line tool: one
# binary with subcommands.
add_library(asperity_harness STATIC jobs.cpp harness.cpp report.cpp)
target_include_directories(asperity_harness PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(asperity_harness PRIVATE ASPERITY_VERSION="${PROJECT_VERSION}")
target_link_libraries(asperity_harness PUBLIC asperity asperity_exporters nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus)

add_executable(asperity_cli main.cpp)
set_target_properties(asperity_cli PROPERTIES OUTPUT_NAME asperity
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(asperity_cli PRIVATE asperity_harness CLI11::CLI11 TBB::tbb)
install(TARGETS asperity_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
