#!/usr/bin/env bash
# The project's test command: builds the solver (Release, warnings as errors) and runs every test:
# C++ physics and stability (GoogleTest), the Python analysis (pytest) and the whole CI-config
# pipeline (label pipeline), all through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSILO_WERROR=ON
cmake --build build -j2
# Sequential: each solver test may use both cores itself.
ctest --test-dir build --output-on-failure "$@"
