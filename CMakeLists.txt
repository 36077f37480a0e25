cmake_minimum_required(VERSION 3.25)
project(asperity VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Rough implicit surfaces after Hart 1995: fields, tracing, export, comparison")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ASPERITY_BUILD_TESTS "Build the unit and integration tests" ON)
option(ASPERITY_BUILD_BENCH "Build the Google Benchmark programs" ON)
# libFuzzer targets (fuzz/): the core library alone, built with clang, ASan, UBSan and
# coverage instrumentation. A tree of its own: CC=clang-14 CXX=clang++-14 cmake -DASPERITY_FUZZ=ON.
option(ASPERITY_FUZZ "Build only the core library and the libFuzzer targets" OFF)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)

find_package(tomlplusplus REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian's OpenImageIO package lists /usr/include/opencv4 among its include directories
# without depending on OpenCV; drop directories that do not exist rather than pull it in.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_includes EXCLUDE REGEX "opencv4")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_includes}")
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)

# The exact evaluator must round like POV-Ray's function VM: no FMA contraction anywhere
# in the library, and no fast-math.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)

# Every source includes the libraries' headers as "asperity/<folder>/<file>.h", the form an
# installed program uses (include/asperity/...). In the build tree that folder is links to
# the source folders of core/ and exporters/.
set(ASPERITY_INCLUDE_ROOT ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${ASPERITY_INCLUDE_ROOT}/asperity)
file(GLOB _asperity_folders LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/core/* ${PROJECT_SOURCE_DIR}/exporters/*)
foreach(_folder IN LISTS _asperity_folders)
  if(IS_DIRECTORY ${_folder})
    get_filename_component(_name ${_folder} NAME)
    file(CREATE_LINK ${_folder} ${ASPERITY_INCLUDE_ROOT}/asperity/${_name} SYMBOLIC)
  endif()
endforeach()

if(ASPERITY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ASPERITY_FUZZ needs clang (libFuzzer): CC=clang-14 CXX=clang++-14")
  endif()
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(core)
  add_subdirectory(fuzz)
  return()
endif()

add_subdirectory(core)
add_subdirectory(exporters)
add_subdirectory(harness)
add_subdirectory(cli)
option(ASPERITY_BUILD_PYTHON "Build the asperity Python module (pybind11)" ON)
if(ASPERITY_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(ASPERITY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ASPERITY_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- the CMake package: find_package(asperity) ----------------------------------------------
include(CMakePackageConfigHelpers)
install(EXPORT asperityTargets NAMESPACE asperity::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asperity)
configure_package_config_file(cmake/asperityConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/asperityConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asperity)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/asperityConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/asperityConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/asperityConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asperity)
