# The comparison harness (jobs, metrics, report) and the voxel study: a library the command
# line (cli/) uses.
add_library(asperity_harness STATIC jobs.cpp harness.cpp report.cpp sweep_report.cpp blend_report.cpp slurm.cpp voxel_study.cpp)
target_include_directories(asperity_harness PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(asperity_harness PRIVATE ASPERITY_VERSION="${PROJECT_VERSION}")
target_link_libraries(asperity_harness PUBLIC asperity asperity_exporters nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus)
