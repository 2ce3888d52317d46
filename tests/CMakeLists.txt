find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per label; each test case is registered with CTest and carries the label.
function(silo_test name label)
  add_executable(${name} cpp/${name}.cpp)
  target_link_libraries(${name} PRIVATE silo_core GTest::gtest_main)
  target_include_directories(${name} PRIVATE cpp)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

silo_test(test_physics physics)
silo_test(test_hertz physics)
silo_test(test_vibration physics)
silo_test(test_stability stability)
silo_test(test_determinism stability)
silo_test(test_governor stability)
silo_test(test_input physics)
silo_test(test_shapes physics)
silo_test(test_surfaces physics)
silo_test(test_faults input)
silo_test(test_fill physics)
target_compile_definitions(test_fill PRIVATE SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_fill silo)
# The fault tests run the real binary (as a user would), under the same build flags.
target_compile_definitions(test_faults PRIVATE SILO_BINARY="$<TARGET_FILE:silo>")
add_dependencies(test_faults silo)
# The same command line with a test-only hook (SILO_TEST_KILL_AT) that stops it inside a write: built
# for the tests only, never the `silo` the pipeline runs (docs/reliability.md, "Faults injected on purpose").
add_executable(silo_fault_injection ${PROJECT_SOURCE_DIR}/solver/app/main.cpp)
target_include_directories(silo_fault_injection PRIVATE ${PROJECT_BINARY_DIR}/solver/generated)
target_link_libraries(silo_fault_injection PRIVATE silo_core CLI11::CLI11)
target_compile_definitions(silo_fault_injection PRIVATE SILO_FAULT_INJECTION)
add_dependencies(silo_fault_injection silo_revision)
target_compile_definitions(test_faults PRIVATE SILO_FAULT_BINARY="$<TARGET_FILE:silo_fault_injection>")
add_dependencies(test_faults silo_fault_injection)

# The analysis package (pytest, under Debian's interpreter, which has numpy, pandas, h5py, ...).
add_test(NAME python_analysis COMMAND /usr/bin/python3 -m pytest -q ${CMAKE_SOURCE_DIR}/tests/python
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python_analysis PROPERTIES LABELS python TIMEOUT 900)
set_tests_properties(python_analysis PROPERTIES ENVIRONMENT SILO_BINARY=$<TARGET_FILE:silo>)  # the binary test_cli.py etc. run

# The whole DAG on the CI config, in a temporary folder.
add_test(NAME pipeline_ci COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/pipeline/run_ci.py --cores 2
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(pipeline_ci PROPERTIES LABELS pipeline TIMEOUT 1800)
