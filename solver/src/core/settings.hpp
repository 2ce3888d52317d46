// The simulation core's process-wide knobs, all in one place. Each changes how a step is run, never
// what it computes: the same bits whichever way (the determinism suite runs both sides of each).
#pragma once

namespace silo {

struct CoreSettings {
  // Below this many grains a step is too short for threads to pay: loops run serially.
  long parallel_threshold = 2000;
  // Whether step() may run on one thread where that is faster (thread_governor.hpp); off for
  // benchmarks that time a fixed thread count (silo: SILO_FIXED_THREADS in the environment).
  bool adaptive_threads = true;
  // Whether the silo's five surfaces are folded into the per-grain pass (on) or get one pass each
  // (the generic path any other surface takes). A knob for the tests, which run both.
  bool fold_silo_walls = true;
  // Whether the pair pass tests its listed pairs 8 at a time with AVX-512 where the CPU has it (on), or
  // one at a time with the portable loop (off: the path of any other CPU). A knob for the tests.
  bool vector_pair_test = true;
};

// The one instance; tests and the command line set it before they build a Simulation.
CoreSettings& core_settings();

}  // namespace silo
