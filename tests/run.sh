#!/usr/bin/env bash
# The project's test command: builds the solver (Release, warnings as errors) and runs every test:
# C++ physics and stability (GoogleTest), the Python analysis (pytest) and the whole CI-config
# pipeline (label pipeline), all through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSILO_WERROR=ON
cmake --build build -j2              # the solver: CMake's default target
cmake --build build/tests -j2        # the tests and the fault-injection binary (outside the default target)
if [ -d build/bench ]; then cmake --build build/bench -j2; fi   # the micro-benchmarks (build/bin/bench_effects)
# Two tests at a time: the pipeline's DAG and the Python suite, the two long ones, overlap (6.5 min
# instead of 10 on this 2-core machine). No result depends on the load: a solver test's threads give
# the same bits however busy the cores are, and no test asserts a time.
ctest --test-dir build --output-on-failure -j2 "$@"
