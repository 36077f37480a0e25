find_package(GTest REQUIRED)
add_executable(asperity_tests
  field/field_test.cpp
)
target_link_libraries(asperity_tests PRIVATE asperity GTest::gtest_main)
target_compile_definitions(asperity_tests PRIVATE ASPERITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(asperity_tests DISCOVERY_TIMEOUT 60)
