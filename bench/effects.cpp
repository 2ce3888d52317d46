// What each effect costs. Run: build/bin/bench_effects
//  - the contact law alone, frictional against frictionless (per contact);
//  - a settled 2000-grain silo stepped with the effects switched on one by one: a frictionless wall,
//    a scene without obstacle, mu = 0 everywhere (no history, no rotation).
// A disabled effect must cost nothing: the scene without an obstacle must not be slower than one
// whose obstacle sits idle far above the grains.
#include <benchmark/benchmark.h>

#include <random>

#include "fixture.hpp"
#include "stages/stages.hpp"
#include "io/state_io.hpp"

using namespace silo;
using namespace silo::test;

template <bool Friction>
static void BM_spring_dashpot(benchmark::State& st) {
  const SpringDashpot law{1e6, 200, 2e6 / 7, 200, 0.4};
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> n(1024), v(1024);
  for (int i = 0; i < 1024; ++i) n[i] = Vec3(u(rng), u(rng), u(rng)).normalized(), v[i] = Vec3(u(rng), u(rng), u(rng));
  Vec3 shear = Vec3::Zero();
  size_t i = 0;
  for (auto _ : st) {
    ContactForce f = contact_force<Friction>(law, 1e-3, n[i & 1023], v[i & 1023], 0.26, 0.25, shear, 1e-4);
    benchmark::DoNotOptimize(f);
    ++i;
  }
}
BENCHMARK(BM_spring_dashpot<true>);
BENCHMARK(BM_spring_dashpot<false>);

namespace {
std::string silo_text(const std::string& front, const std::string& grain_mu, const std::string& walls_mu,
                      const std::string& obstacle) {
  std::string t = base_scene_text();
  t = with(t, "count", "2000");
  t = with(t, "width", "30");
  t = with(t, "aperture", "6");
  t = with(t, "top_y", "110");
  t = with(t, "front", front);
  t = with(t, "rear", front);
  t = with(t, "side", walls_mu);
  t = with(t, "base", walls_mu);
  t = with(t, "kinetic_energy_per_grain", "1.0e-4");
  t = std::regex_replace(t, std::regex("  mu: 0.4\n"), "  mu: " + grain_mu + "\n");
  return t + obstacle;
}

// A settled packing, made once.
const Simulation::GrainState& settled() {
  static Simulation::GrainState g = [] {
    const Scene s = scene_from(silo_text("0.4", "0.4", "0.4", ""));
    const std::string path = "/tmp/silo-bench-effects-fill.h5";
    run_fill(s, path);
    return read_state(path).grains;
  }();
  return g;
}

void step_scene(benchmark::State& st, const std::string& text) {
  Simulation sim(scene_from(text));
  sim.set_outlet_open(false);
  sim.set_grains(settled());
  for (auto _ : st) sim.step(10);
  st.counters["ns_per_particle_step"] =
      benchmark::Counter(double(st.iterations()) * 10 * sim.grain_count(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
}  // namespace

static void BM_silo_rough_walls_with_idle_obstacle(benchmark::State& st) {
  step_scene(st, silo_text("0.4", "0.4", "0.4", obstacle_block(6, 90)));  // obstacle far above the fill
}
static void BM_silo_rough_walls_no_obstacle(benchmark::State& st) { step_scene(st, silo_text("0.4", "0.4", "0.4", "")); }
static void BM_silo_smooth_walls_no_obstacle(benchmark::State& st) { step_scene(st, silo_text("0.0", "0.4", "0.4", "")); }
static void BM_silo_frictionless_everywhere(benchmark::State& st) { step_scene(st, silo_text("0.0", "0.0", "0.0", "")); }
BENCHMARK(BM_silo_rough_walls_with_idle_obstacle)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_silo_rough_walls_no_obstacle)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_silo_smooth_walls_no_obstacle)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_silo_frictionless_everywhere)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
