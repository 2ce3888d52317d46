cmake_minimum_required(VERSION 3.18)
project(silo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SILO_WERROR "Treat warnings as errors" OFF)
option(SILO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SILO_TESTS "Build the tests" ON)
option(SILO_BENCHMARKS "Build the micro-benchmarks" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED)  # the command line (header-only, Debian's libcli11-dev)

add_compile_options(-Wall -Wextra)
# Bitwise reproducibility whatever the thread count or vector lane: no fused multiply-add contraction.
add_compile_options(-ffp-contract=off)
# The contact law's lanes vectorise (solver/src/core/forces.cpp): sqrt never sets errno, and floating-point
# operations may be evaluated on lanes whose result is then discarded (no trap is ever enabled).
# Neither changes a single result: no reassociation, no fused multiply-add.
add_compile_options(-fno-math-errno -fno-trapping-math)
if(SILO_WERROR)
  add_compile_options(-Werror)
endif()
if(SILO_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized inside <regex> and Eigen under the sanitizers.
  # -O1, AddressSanitizer's recommended level (after the build type's -O2, so it wins), and no
  # variable-location tracking (the line tables of the reports' stack traces stay): forces.cpp then
  # compiles in ~2 minutes instead of ~10, the tests run no slower (measured, docs/performance.md).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -Wno-maybe-uninitialized -O1 -fno-var-tracking-assignments)
  add_link_options(-fsanitize=address,undefined)
  # One copy of the per-grain visit, not one per instruction set (forces.cpp): the sanitizers check
  # memory, the copies are the same source, and three copies of each of its instantiations took
  # the assembler 15 minutes and 7 GB here.
  add_compile_definitions(SILO_ONE_VISIT_COPY)
endif()

add_subdirectory(solver)

# `cmake --install build --prefix PREFIX`: the solver and its man page (checked against the binary's
# help by tests/python/test_cli.py); tests/python/test_install.py installs into a temporary prefix.
include(GNUInstallDirs)
install(TARGETS silo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES docs/silo.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

if(SILO_TESTS)
  enable_testing()
  # outside the default target, so that `cmake --build build` (the pipeline's build_solver) builds only
  # the solver; tests/run.sh builds build/tests and build/bench as well
  add_subdirectory(tests EXCLUDE_FROM_ALL)
endif()
if(SILO_BENCHMARKS)
  add_subdirectory(bench EXCLUDE_FROM_ALL)
endif()
