# The asperity command-line tool: one binary with subcommands.
add_executable(asperity_cli main.cpp)
set_target_properties(asperity_cli PROPERTIES OUTPUT_NAME asperity
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(asperity_cli PRIVATE asperity CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS asperity_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
