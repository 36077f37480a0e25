# libFuzzer targets over the core library (see the top-level ASPERITY_FUZZ option and
# scripts/fuzz.sh, which builds and runs them).
foreach(target scene rifs eval)
  add_executable(${target}_fuzzer ${target}_fuzzer.cpp)
  target_link_libraries(${target}_fuzzer PRIVATE asperity)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
endforeach()
