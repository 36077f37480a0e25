# libasperity: fields, evaluation, noise, scene files, rendering, meshing.
add_library(asperity SHARED
  math/vec.cpp
  util/files.cpp
  util/process.cpp
  util/progress.cpp
  field/field.cpp
  field/fillet.cpp
  field/shapes.cpp
  field/primitive.cpp
  noise/fbm.cpp
  noise/noise_batch.cpp
  fractal/frontier.cpp
  fractal/rifs.cpp
  fractal/fields.cpp
  eval/tape.cpp
  eval/bulge.cpp
  eval/evaluator.cpp
  eval/lipschitz.cpp
  eval/float_error.cpp
  eval/slope.cpp
  eval/prune.cpp
  eval/points.cpp
  eval/summary.cpp
  scene/expr.cpp
  scene/builtins.cpp
  scene/scene.cpp
  scene/render_options.cpp
  scene/vm_import.cpp
  image/image.cpp
  image/pixels.cpp
  render/blend_views.cpp
  render/plot.cpp
  render/camera.cpp
  render/tracer.cpp
  render/renderer.cpp
  render/volume.cpp
  image/compare.cpp
  image/orientation.cpp
  mesh/qef.cpp
  mesh/mesh.cpp
  mesh/dual_contour.cpp
)
# The primitives (core/primitives): one file each, registering itself; adding a file adds it.
file(GLOB ASPERITY_PRIMITIVES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/primitives/*.cpp)
target_sources(asperity PRIVATE ${ASPERITY_PRIMITIVES})
add_library(asperity::asperity ALIAS asperity)
set_target_properties(asperity PROPERTIES OUTPUT_NAME asperity VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(asperity PUBLIC
  $<BUILD_INTERFACE:${ASPERITY_INCLUDE_ROOT}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(asperity PRIVATE tomlplusplus::tomlplusplus OpenImageIO::OpenImageIO TBB::tbb Eigen3::Eigen)

install(TARGETS asperity EXPORT asperityTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/asperity
  FILES_MATCHING PATTERN "*.h")
