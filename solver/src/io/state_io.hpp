// State files (docs/output-format.md): everything needed to continue a run exactly.
#pragma once

#include <hdf5.h>

#include <string>

#include "base/rng.hpp"
#include "core/simulation.hpp"

namespace silo {

// 2: surface histories by name (surfaces/<name>/shear), obstacle/position. 3: attribute_checksum.
// Versions 1 and 2 are still read (without a checksum of their attributes).
inline constexpr int64_t state_format_version = 3;

struct State {
  Scene scene;  // the scene the state was made with
  std::string stage;
  long step = 0;
  bool outlet_open = false;
  int64_t outflow_fixed = 0, outflow_count = 0;
  Simulation::GrainState grains;
  std::vector<PairHistory> pairs;
  SurfaceHistories surface_shear;
  Rng rng;
};

void write_state(const std::string& path, const Simulation& sim, const std::string& stage, const Rng& rng);
// The same into an open output file (h5::AtomicFile), for a command that commits several outputs together.
void write_state(hid_t file, const Simulation& sim, const std::string& stage, const Rng& rng);
// Throws InputError for a missing, truncated or foreign file, another format version, a layout that is
// not its version's, a missing or extra history, edited attributes, or a broken invariant.
State read_state(const std::string& path);
// "fnv1a64:<16 hex digits>" over the state's attributes and its stored scene (docs/output-format.md):
// what its attribute_checksum must say.
std::string attribute_checksum(hid_t file);

// Rebuild a simulation from a state, for `scene` (which must not differ physically). Forces are
// taken from the state so that the continuation is bitwise that of one long run.
Simulation resume(const Scene& scene, const State& st, const std::string& state_path);

}  // namespace silo
