find_package(benchmark REQUIRED)
# Micro-benchmarks of the contact law and of the cost of each effect (a switched-off effect costs nothing).
add_executable(bench_effects effects.cpp)
target_link_libraries(bench_effects PRIVATE silo_core benchmark::benchmark)
target_include_directories(bench_effects PRIVATE ${CMAKE_SOURCE_DIR}/tests/cpp)
# The machine's ceilings for the step's roofline: bandwidth per working set, latency, arithmetic peak.
add_executable(bench_machine machine.cpp)
target_link_libraries(bench_machine PRIVATE OpenMP::OpenMP_CXX)
# Cost as the work grows: the paper's silo widened by side-by-side copies of a steady state (issue 19, item 5).
add_executable(bench_scaling scaling.cpp)
target_link_libraries(bench_scaling PRIVATE silo_core OpenMP::OpenMP_CXX)
