find_package(benchmark REQUIRED)

add_executable(eval_bench eval_bench.cpp)
target_link_libraries(eval_bench PRIVATE asperity benchmark::benchmark)

# The search behind kNoiseLipschitz (a few minutes; not part of the tests).
add_executable(noise_lipschitz_search noise_lipschitz_search.cpp)
target_include_directories(noise_lipschitz_search PRIVATE ${PROJECT_SOURCE_DIR}/core)
