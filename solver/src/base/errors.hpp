// The two kinds of failure every layer reports, and their exit codes (docs/cli.md).
#pragma once

#include <stdexcept>

namespace silo {

// Bad input (scene, state, options): exit code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Failure during a run (instability, I/O): exit code 1.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace silo
