// The assembled silo: grains, the interactions the scene calls for, the neighbour list and the
// velocity-Verlet integrator. Which effects exist is decided once, here, from the scene.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include "particles/grains.hpp"
#include "core/neighbour.hpp"
#include "scene/scene.hpp"
#include "geometry/surface.hpp"
#include "base/thread_governor.hpp"

namespace silo {

// What the scene calls for, decided once: a frictionless surface keeps no history and runs the
// normal-only path; no obstacle means no bumps anywhere; no friction anywhere, no rotation.
struct Effects {
  bool grain_friction, obstacle, obstacle_friction, rotation;
  std::vector<std::string> surface_names;
  std::vector<bool> surface_friction;  // per surface, in the scene's order
  std::vector<bool> surface_moving;    // per surface: it vibrates (surfaces.<name>.motion)
  std::string describe() const;
};

// The laws of an assembled scene, typed once (forces.cpp: assemble_for): the grains', the bumps',
// each surface's, all of the scene's one law type.
template <class Law>
struct LawsOf {
  Law grains, bumps;
  std::vector<Law> surfaces;  // the scene's order
};
template <class Registered>
struct AssembledLaws;
template <class... Law>
struct AssembledLaws<std::tuple<Law...>> {
  using type = std::variant<std::monostate, LawsOf<Law>...>;
};

// The tangential history of every grain against each frictional surface, by surface name, in id order.
using SurfaceHistories = std::map<std::string, std::vector<Vec3>>;

// A stored tangential history, keyed by the pair of ids (lower, higher). Obstacle bumps have ids
// grain_count + bump index.
struct PairHistory {
  int64_t lo, hi;
  Vec3 shear;
};

// The threads a scene of `grains` grains runs on: all of OpenMP's, or one below the parallel threshold.
int threads_for(long grains);
// The instruction set of the copy the loader picked of the pair pass's law and of the per-grain visit
// (forces.cpp; the same bits on each): avx512f, avx2 or sse2.
const char* law_copy();
const char* visit_copy();
// The pair pass's test of its listed pairs: "avx512f" (8 pairs at a time) or "scalar" (forces.cpp).
const char* pair_test_copy();
// Whether step() may run on one thread where that is faster (thread_governor.hpp); on by default,
// off for benchmarks that time a fixed thread count (silo: SILO_FIXED_THREADS in the environment).
bool adaptive_threads();
void set_adaptive_threads(bool on);
// Whether the silo's five surfaces are folded into the per-grain pass (on) or get one pass each (the
// generic path any other surface takes); the same bits either way. A knob for the tests, which run both.
bool fold_silo_walls();
void set_fold_silo_walls(bool on);

template <class Law>
struct GrainVisit;  // forces.cpp: one thread's setup of the per-grain visit

class Simulation {
 public:
  // `top_y` overrides the top of the periodic box (the fill uses a taller box than the flow).
  explicit Simulation(const Scene& scene, double top_y);
  explicit Simulation(const Scene& scene) : Simulation(scene, scene.recirculation.top_y) {}

  const Scene& scene() const { return scene_; }
  const Effects& effects() const { return effects_; }
  // The threads the passes use, and why fewer than asked (a small scene runs serial).
  std::string threading() const;
  // How the steps so far were shared between all threads and one (the governor's choice).
  std::string thread_use() const;

  // Replace all grains; arrays in id order (ids 0..N-1). Forces are computed unless given.
  struct GrainState {
    std::vector<Vec3> position, velocity, omega, force, torque;
    std::vector<double> diameter;
    // Where the grains were at the last neighbour-list build. Given, set_grains builds the lists from
    // them, so that a continued run sums in the order (NeighbourList's tiles) and rebuilds at the steps
    // of the run that did not stop; empty, from the positions.
    std::vector<Vec3> reference;
  };
  void set_grains(const GrainState& s, const std::vector<PairHistory>& pairs = {},
                  const SurfaceHistories& surface_shear = {});
  GrainState grains_by_id() const;
  std::vector<PairHistory> pair_histories() const;
  SurfaceHistories surface_histories() const;
  // The surfaces, as the passes see them (geometry and law).
  const std::vector<Surface>& surfaces() const { return surfaces_; }

  void set_outlet_open(bool open) { outlet_open_ = open; }
  bool outlet_open() const { return outlet_open_; }

  // Advance n steps. Throws RunError on a non-finite value or an overlap above the bound.
  void step(long n = 1);

  long step_count() const { return step_; }
  void set_step_count(long s) { step_ = s; }
  double time() const { return step_ * scene_.integration.dt; }
  size_t grain_count() const { return g_.size(); }
  const FixedGrains& obstacle_grains() const { return bumps_; }

  // Net mass and number of grains that crossed the outlet plane downward (cumulative).
  double outflow_mass() const { return outflow_fixed_ * mass_quantum; }
  int64_t outflow_count() const { return outflow_count_; }
  void set_outflow(int64_t fixed, int64_t count) { outflow_fixed_ = fixed, outflow_count_ = count; }
  int64_t outflow_fixed() const { return outflow_fixed_; }

  // Global observables of the last force evaluation / current state (order-independent).
  double kinetic_energy() const;
  // Its translational part alone (no spin), and the speed of the fastest grain.
  double translational_energy() const;
  double max_speed() const;
  // The grain (id) that carries the most kinetic energy, spin included.
  int64_t most_energetic_grain() const;
  long contact_count() const { return contacts_; }
  // The contacts of the last force evaluation, for full snapshots (docs/output-format.md): made on
  // demand from the positions and the pair forces that evaluation kept (keep_pair_forces, below), so
  // the steps that end in no snapshot pay nothing for them.
  struct ContactSnapshot {
    std::vector<int32_t> count;        // per grain, id order: the grains, bumps and surfaces it touches
    std::vector<int64_t> pairs;        // each grain-grain contact once: lower id, higher id; by id
    std::vector<double> normal_force;  // per contact: the pair force's normal part, > 0 pushing apart
  };
  ContactSnapshot contact_snapshot() const;
  // Whether the force evaluations keep every touching pair's force in its slot, which contact_snapshot
  // reads. Off (the default) they keep only the cross pairs' (NeighbourList's tiles), all a step needs;
  // either way the same bits. The sample stage turns it on for the frames that end in a snapshot.
  void keep_pair_forces(bool on) { keep_pair_forces_ = on; }
  double max_overlap() const { return max_overlap_; }
  long neighbour_rebuilds() const { return rebuilds_; }
  size_t neighbour_pairs() const { return nl_.pair_i.size(); }
  // Wall-clock seconds spent in each part of the step since construction: where the time goes.
  struct Timing {
    std::string part;
    double seconds;
  };
  std::vector<Timing> timings() const;

  // Read access for output (memory order; use id() to name a grain).
  const Grains& grains() const { return g_; }
  uint32_t index_of(int64_t id) const { return index_of_id_[id]; }

  // Fixed-point unit of the outflow counter: integer sums are exact, so the counter does not
  // depend on the order in which threads add crossings.
  static constexpr double mass_quantum = 1.0 / 1099511627776.0;  // 2^-40

 private:
  void rebuild();
  // How far a grain may move from where it was at the last rebuild before the next one: half the skin, so
  // that no pair closer than their reach goes unlisted. step() rebuilds beyond it; find_near_walls relies on it.
  double rebuild_drift() const { return 0.5 * scene_.integration.skin; }
  // The histories of the current lists (or of a state's, before the first rebuild) by the lower id
  // of their pair: bucket lo holds (higher id, shear), by higher id. Bumps have ids N + index.
  struct HistoryIndex {
    std::vector<uint32_t> start;
    std::vector<int64_t> hi;
    std::vector<Vec3> shear;
    bool empty() const { return hi.empty(); }
    const Vec3* find(int64_t lo, int64_t h) const {
      for (uint32_t e = start[lo]; e < start[lo + 1]; ++e)
        if (hi[e] == h) return &shear[e];
      return nullptr;
    }
  };
  HistoryIndex history_index() const;
  void compute_forces();
  // Force passes (forces.cpp); assemble() picks, once, the instantiations this scene needs.
  void assemble();
  template <class Law> void assemble_for();
  // A force pass and its argument (the surface's index for a surface pass).
  template <class Law, bool Friction> void pair_pass(size_t);
  // Per grain, once: the pair pass's sums, gravity, the obstacle's bumps.
  template <class Law, bool PairTorque, bool Rotation, bool Obstacle, bool ObstacleFriction, bool Walls>
  void grain_pass(size_t);
  template <class Law, bool PairTorque, bool Rotation, bool Obstacle, bool ObstacleFriction, bool Walls>
  void visit_block(GrainVisit<Law>& v, long block);
  template <class Law, class Kind, bool Friction, bool Moving> void surface_pass(size_t surface);
  using SurfacePass = void (Simulation::*)(size_t);
  template <class Law> static SurfacePass surface_pass_for(const Plane& p, bool friction, bool moving);
  template <bool Rotation, bool Carry> bool kick_drift();
  template <bool Rotation> void kick();
  using Pass = void (Simulation::*)();
  struct ForcePass {
    void (Simulation::*run)(size_t);
    size_t arg;
  };
  AssembledLaws<RegisteredLaws>::type laws_;
  std::vector<ForcePass> force_passes_;
  std::vector<std::string> pass_names_;
  std::vector<double> pass_seconds_;  // per force pass, then integration, then neighbour rebuilds
  double integrate_seconds_ = 0, rebuild_seconds_ = 0;
  bool (Simulation::*kick_drift_)() = nullptr;
  bool (Simulation::*kick_carry_drift_)() = nullptr;  // with the previous step's second half-kick
  Pass kick_ = nullptr;
  double max_displacement2_ = 0;

  void check_stability() const;
  [[noreturn]] void report_bad_grain() const;

  Scene scene_;
  Effects effects_;
  CellGrid grid_;
  Grains g_;
  std::vector<uint32_t> index_of_id_;
  FixedGrains bumps_;
  NeighbourList nl_;

  // Contact histories, aligned with the neighbour list's pairs and fixed candidates.
  VecArray pair_shear_, fixed_shear_;
  // Per-pair results of the pair pass: what a cross pair's second grain gathers (NeighbourList's tiles),
  // and the contact snapshot.
  VecArray pair_force_, pair_nxft_;
  // Per grain: the force and torque of its tile's pairs, summed by the pair pass, read and zeroed by the
  // visit (zero between steps).
  VecArray pair_sum_force_, pair_sum_torque_;
  // Per block of the pair pass's lanes, bit l: pair l's slots may hold nonzero answers (it touched at
  // the last pass); all set after a rebuild, when the carry may have left a history anywhere. Tile t's
  // blocks start at tile_block_[t].
  std::vector<uint64_t> pair_answered_;
  std::vector<uint32_t> tile_block_;
  // Each grain's centre and radius, (x, y, z, R): one 32-byte load of it for the pair pass's vector
  // test. Made at each rebuild (refresh_centres: grains sorted, radii moved), which set_grains ends
  // with; kept by each drift, which comes before any force evaluation but set_grains' own.
  std::vector<double> centre_radius_;
  void refresh_centres();
  bool keep_pair_forces_ = false, pair_forces_kept_ = false;  // asked for; done at the last pair pass
  std::vector<Surface> surfaces_;
  std::vector<VecArray> surface_shear_;  // per surface; empty for a frictionless one
  // With the silo's walls folded into the visit: per grain (memory order), bit s set where the silo's
  // surface s, the left or right wall or the base, may touch it before the next rebuild (forces.cpp,
  // find_near_walls). The faces' bits stay clear: the visit tests the front and rear walls always.
  bool folded_walls_ = false;
  std::vector<uint8_t> near_walls_;
  void find_near_walls();
  std::vector<PairHistory> pending_;  // histories to attach at the next rebuild
  VecArray reference_;                // positions at the last rebuild

  bool outlet_open_ = false;
  long step_ = 0, rebuilds_ = 0;
  int64_t outflow_fixed_ = 0, outflow_count_ = 0;
  long contacts_ = 0;
  double max_overlap_ = 0;
  bool need_rebuild_ = true;
  bool parallel_ = false;  // grain_count() >= parallel_threshold
  ThreadGovernor governor_;
};

}  // namespace silo
