// The pipeline's stages (docs/cli.md): fill, equilibrate, sample, and plain steps for benchmarks.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "scene.hpp"

namespace silo {

struct FillReport {
  double fill_height, max_height, max_overlap, simulated_time, wall_seconds;
  long grains, steps;
};

// What `silo check` and the fill refuse beyond the scene's own keys: a time step too coarse for the
// collision, no gravity, an obstacle above the top of the fill's loose lattice. Throws InputError.
void check_feasible(const Scene& scene);

// The fill's loose lattice: `count` free sites (x, y) from height y_from up, clear of the obstacle, row by
// row mirror-symmetric about x = 0 (the top row, partial, fills from the left); top: the lattice's top.
std::vector<std::pair<double, double>> lattice_sites(const Scene& scene, double y_from, size_t count, double& top);
FillReport run_fill(const Scene& scene, const std::string& out);
void run_equilibrate(const Scene& scene, const std::string& state_in, const std::string& out);
void run_sample(const Scene& scene, const std::string& state_in, const std::string& out, const std::string& frames_out);
// Plain steps (no sample output); returns the wall seconds spent in Simulation::step.
double run_steps(const Scene& scene, const std::string& state_in, const std::string& out, long steps);
std::string state_info_json(const std::string& state_path);

}  // namespace silo
