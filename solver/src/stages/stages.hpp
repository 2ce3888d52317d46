// The pipeline's stages (docs/cli.md): fill, equilibrate, sample, and plain steps for benchmarks.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "scene/scene.hpp"

namespace silo {

struct FillReport {
  double fill_height, max_height, max_overlap, simulated_time, wall_seconds;
  long grains, steps;
};

// What `silo check` and the fill refuse beyond the scene's own keys: a time step too coarse for the
// collision, no gravity, an obstacle above the top of the fill's loose lattice, a fill that needs more
// memory than the machine has. Throws InputError.
void check_feasible(const Scene& scene);

// The memory a stage needs at its peak, in bytes, from the scene alone (docs/reliability.md, "Memory"):
// an upper estimate, measured against the resident size of real runs.
struct MemoryEstimate {
  double fill, sample;
  const char* sample_key;  // the key that sets most of a sample set's: sample.frames or sample.snapshot_every
};
MemoryEstimate memory_estimate(const Scene& scene);
// The memory this process can have now, in bytes: MemAvailable of /proc/meminfo, or less where a cgroup
// limit leaves less; where: the source of the number. Infinite when neither can be read.
double available_memory(std::string* where = nullptr);
// Throws InputError naming `key`, with the estimate, when `bytes` exceed the available memory.
void check_memory(const Scene& scene, const std::string& stage, const std::string& key, double bytes);
// "1.5 GiB": a byte count for people.
std::string format_bytes(double bytes);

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
