find_package(benchmark REQUIRED)

add_executable(eval_bench eval_bench.cpp)
target_link_libraries(eval_bench PRIVATE asperity benchmark::benchmark)
target_compile_definitions(eval_bench PRIVATE ASPERITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The proof behind kNoiseLipschitz (seconds to minutes; run by hand, its output cited there).
add_executable(noise_lipschitz_proof noise_lipschitz_proof.cpp)
target_include_directories(noise_lipschitz_proof PRIVATE ${ASPERITY_INCLUDE_ROOT})


add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE asperity benchmark::benchmark TBB::tbb)
target_compile_definitions(render_bench PRIVATE ASPERITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(fractal_bench fractal_bench.cpp)
target_link_libraries(fractal_bench PRIVATE asperity benchmark::benchmark)
target_compile_definitions(fractal_bench PRIVATE ASPERITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# asperity's mesher against OpenVDB's volumeToMesh on the same grid.
find_package(OpenVDB REQUIRED)
add_executable(mesh_bench mesh_bench.cpp)
target_link_libraries(mesh_bench PRIVATE asperity asperity_exporters benchmark::benchmark OpenVDB::openvdb)
target_compile_definitions(mesh_bench PRIVATE ASPERITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
