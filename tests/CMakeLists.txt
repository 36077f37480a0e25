find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable; files mirror the source tree (tests/eval tests core/eval, ...).
add_executable(asperity_tests
  field/field_test.cpp
  field/blend_test.cpp
  field/fillet_test.cpp
  eval/bulge_test.cpp
  eval/nodes_test.cpp
  eval/values_test.cpp
  eval/scenes_lipschitz_test.cpp
  eval/prune_test.cpp
  noise/noise_test.cpp
  noise/cellular_test.cpp
  noise/junction_bark_test.cpp
  scene/scene_test.cpp
  scene/vm_import_test.cpp
  render/tracer_test.cpp
  render/volume_test.cpp
  image/compare_test.cpp
  image/orientation_test.cpp
  fractal/rifs_test.cpp
  exporters/povray_test.cpp
  exporters/blender_test.cpp
  exporters/injection_test.cpp
  util/files_test.cpp
  harness/blend_report_test.cpp
  harness/expectations_test.cpp
  harness/slurm_test.cpp
  mesh/mesh_test.cpp
)
target_include_directories(asperity_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(OpenVDB REQUIRED)
target_link_libraries(asperity_tests PRIVATE asperity asperity_exporters asperity_harness GTest::gtest_main
                      OpenVDB::openvdb)
target_compile_definitions(asperity_tests PRIVATE ASPERITY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(asperity_tests DISCOVERY_TIMEOUT 60)

# The command line: bad input exits 2 with file:line:column and writes nothing; the main
# subcommands work on every bundled scene.
add_test(NAME cli.bad_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh $<TARGET_FILE:asperity_cli>
         ${PROJECT_SOURCE_DIR})
# The catalogue of bad and hostile scene files (tests/bad-scenes) through the command line.
add_test(NAME cli.bad_scenes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_scenes.sh $<TARGET_FILE:asperity_cli>
         ${CMAKE_CURRENT_SOURCE_DIR}/bad-scenes)
add_test(NAME cli.bundled_scenes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bundled_scenes.sh
         $<TARGET_FILE:asperity_cli> ${PROJECT_SOURCE_DIR}/scenes)
# A command interrupted mid-way (SIGINT, SIGTERM, SIGKILL; asperity's tracer, POV-Ray,
# Blender): earlier images stay byte for byte, no renderer outlives it, no temporary file is left.
foreach(case render-int povray-int povray-term povray-kill blender-int)
  add_test(NAME cli.interrupt.${case} COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/interrupt_test.py
           $<TARGET_FILE:asperity_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/interrupt-work ${case})
  set_tests_properties(cli.interrupt.${case} PROPERTIES TIMEOUT 300 LABELS renderers)
endforeach()
# cmake --install gives a package that find_package(asperity) finds and links.
# (and, with the Python module built, that the installed module imports).
if(ASPERITY_BUILD_PYTHON)
  set(_installed_python ${ASPERITY_PYTHON_EXECUTABLE})
endif()
add_test(NAME install.find_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh
         ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/install/consumer ${_installed_python})
set_tests_properties(install.find_package PROPERTIES TIMEOUT 300)

# Real folders (tests/cli/real_folders_test.py): every command that starts POV-Ray or Blender
# with hostile folder and file names; one harness run per report folder; a killed run leaves
# the previous report.
foreach(case names lock kill)
  add_test(NAME cli.real_folders.${case} COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/real_folders_test.py
           $<TARGET_FILE:asperity_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/real-folders-work ${case})
  set_tests_properties(cli.real_folders.${case} PROPERTIES TIMEOUT 900 LABELS renderers)
endforeach()

# The harness end to end with the real POV-Ray and Blender (tests/harness/harness_test.py):
# two tiny scenes through all four renderers, a broken exporter caught three times (and on every
# rough or fractal scene against Blender's bars), an empty view
# caught, a renderer
# killed and the harness interrupted without damage to earlier outputs, global options
# passed on to the jobs; a cloud's volumes in three renderers, a doubled density caught; an
# animation sweep's sections, plots, video and VDB sequence (imported by Blender).
foreach(case all mirror halfvoxel meshvoxel mutations volume empty missing kill options sweep)
  add_test(NAME harness.${case} COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/harness/harness_test.py
           $<TARGET_FILE:asperity_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/harness-work ${case})
  set_tests_properties(harness.${case} PROPERTIES TIMEOUT 900 LABELS renderers)
endforeach()

# The Slurm executor on a real one-node cluster started for the test (tests/slurm/slurm_test.py,
# scripts/slurm-local.sh): a sweep through job arrays, a task cancelled mid-run, the results
# equal to the local executor's and reused by it.
add_test(NAME slurm.cluster COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.py
         $<TARGET_FILE:asperity_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm-work)
set_tests_properties(slurm.cluster PROPERTIES TIMEOUT 300 LABELS renderers)

# Mesh files (tests/mesh/formats_test.py): the five formats opened by Blender, admesh and a
# zip reader.
add_test(NAME mesh.formats COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/mesh/formats_test.py
         $<TARGET_FILE:asperity_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mesh-formats-work)
set_tests_properties(mesh.formats PROPERTIES TIMEOUT 600 LABELS renderers)

# The Python module under pytest (tests/python): values against the exact evaluator through
# eval_points, arrays, errors, a render against the CLI's.
if(ASPERITY_BUILD_PYTHON)
  add_executable(eval_points python/eval_points.cpp)
  target_link_libraries(eval_points PRIVATE asperity)
  add_test(NAME python.module
    COMMAND ${ASPERITY_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ASPERITY=$<TARGET_FILE:asperity_cli>;ASPERITY_EVAL_POINTS=$<TARGET_FILE:eval_points>;ASPERITY_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# The Blender add-on in the real Blender, headless (tests/blender/addon_test.py).
if(ASPERITY_BUILD_PYTHON)
  add_test(NAME blender.addon
    COMMAND blender -b --factory-startup --python-exit-code 1
            --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/addon_test.py
            -- ${ASPERITY_ADDON_ZIP} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/blender-addon-work)
  set_tests_properties(blender.addon PROPERTIES
    ENVIRONMENT "BLENDER_USER_SCRIPTS=${CMAKE_CURRENT_BINARY_DIR}/blender-addon-work/scripts;BLENDER_USER_CONFIG=${CMAKE_CURRENT_BINARY_DIR}/blender-addon-work/config"
    TIMEOUT 600)
endif()
