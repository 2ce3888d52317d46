add_library(silo_core STATIC
  src/scene.cpp
  src/obstacle.cpp
  src/neighbour.cpp
  src/simulation.cpp
  src/forces.cpp
  src/stages.cpp
  src/h5.cpp
  src/state_io.cpp
  src/sample_writer.cpp
  src/progress.cpp
  src/output.cpp
)
target_include_directories(silo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
target_compile_definitions(silo_core PUBLIC SILO_VERSION="${PROJECT_VERSION}")
target_link_libraries(silo_core PUBLIC Eigen3::Eigen ${HDF5_C_LIBRARIES} OpenMP::OpenMP_CXX yaml-cpp nlohmann_json::nlohmann_json)

add_executable(silo app/main.cpp)
target_link_libraries(silo PRIVATE silo_core)
