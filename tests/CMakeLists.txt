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
silo_test(test_stability stability)
silo_test(test_determinism stability)
silo_test(test_input physics)
