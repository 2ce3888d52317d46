// The pipeline's stages (docs/cli.md): fill, equilibrate, sample, and plain steps for benchmarks.
#pragma once

#include <string>

#include "scene.hpp"

namespace silo {

struct FillReport {
  double fill_height, max_height, max_overlap, simulated_time, wall_seconds;
  long grains, steps;
};

// What `silo check` and the fill refuse beyond the scene's own keys: a time step too coarse for the
// collision, no gravity, an obstacle above the top of the fill's loose lattice. Throws InputError.
void check_feasible(const Scene& scene);

FillReport run_fill(const Scene& scene, const std::string& out);
void run_equilibrate(const Scene& scene, const std::string& state_in, const std::string& out);
void run_sample(const Scene& scene, const std::string& state_in, const std::string& out, const std::string& frames_out);
// Plain steps (no sample output); returns the wall seconds spent in Simulation::step.
double run_steps(const Scene& scene, const std::string& state_in, const std::string& out, long steps);
std::string state_info_json(const std::string& state_path);

}  // namespace silo
