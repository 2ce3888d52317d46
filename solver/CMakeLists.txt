# The layers, bottom to top; a file includes only its own layer's and those below (tests/solver_layers.py
# checks it, docs/architecture.md draws it).
add_library(silo_core STATIC
  src/geometry/surface.cpp
  src/geometry/obstacle.cpp
  src/scene/scene.cpp
  src/scene/format1.cpp
  src/scene/silo_surfaces.cpp
  src/core/neighbour.cpp
  src/core/simulation.cpp
  src/core/forces.cpp
  src/io/output.cpp
  src/io/h5.cpp
  src/io/state_io.cpp
  src/io/sample_writer.cpp
  src/stages/stages.cpp
  src/stages/progress.cpp
)
target_include_directories(silo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
target_compile_definitions(silo_core PUBLIC SILO_VERSION="${PROJECT_VERSION}")
target_link_libraries(silo_core PUBLIC Eigen3::Eigen ${HDF5_C_LIBRARIES} OpenMP::OpenMP_CXX yaml-cpp nlohmann_json::nlohmann_json)

# The git revision `silo --version` prints, found at every build (not at configure time): the target
# rewrites generated/silo_revision.hpp only when the revision or the dirty state changed, so a no-op
# build recompiles nothing and the build after a commit prints the new revision.
set(SILO_REVISION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/silo_revision.hpp)
add_custom_target(silo_revision ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${SILO_REVISION_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${SILO_REVISION_HEADER}
  COMMENT "git revision for silo --version"
  VERBATIM)

add_executable(silo app/main.cpp)
target_include_directories(silo PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(silo PRIVATE silo_core CLI11::CLI11)
add_dependencies(silo silo_revision)
