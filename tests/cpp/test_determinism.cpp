// Same scene and seed give bitwise the same output whatever the thread count, and stopping after a
// stage and continuing from its state gives bitwise the same result as one long run.
#include <gtest/gtest.h>
#include <omp.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "fixture.hpp"
#include "core/neighbour.hpp"
#include "core/settings.hpp"
#include "stages/stages.hpp"
#include "io/state_io.hpp"

using namespace silo;
using namespace silo::test;

namespace {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() / ("silo-det-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

// A small flowing silo with an obstacle and friction everywhere (every history store in use).
std::string flowing_scene(const TempDir& dir) {
  std::string t = base_scene_text();
  t = with(t, "count", "150");
  t = with(t, "top_y", "25");
  t = with_mu(t, "front", "0.4");  // frictional front wall: wall histories too
  t = with(t, "frames", "20");
  // Seed 8: it rests by its total energy (t = 11.25). Some seeds keep their energy as spin (one grain
  // between two others, spinning about their contact normals, which Eqs. (1)-(2) do not resist) and rest
  // by their translation instead (test_fill.cpp); which ones is the realization's.
  t = with(t, "seed", "8");
  t += obstacle_block(3.0, 2.0);
  const std::string path = dir / "scene.yaml";
  std::ofstream(path) << t;
  return path;
}

void expect_same_state(const std::string& a, const std::string& b) {
  const State x = read_state(a), y = read_state(b);
  ASSERT_EQ(x.step, y.step);
  ASSERT_EQ(x.outflow_fixed, y.outflow_fixed);
  ASSERT_EQ(x.outflow_count, y.outflow_count);
  ASSERT_EQ(x.grains.position.size(), y.grains.position.size());
  for (size_t i = 0; i < x.grains.position.size(); ++i) {
    // Bitwise: exact equality of every component.
    ASSERT_EQ(x.grains.position[i], y.grains.position[i]) << "grain " << i;
    ASSERT_EQ(x.grains.velocity[i], y.grains.velocity[i]) << "grain " << i;
    ASSERT_EQ(x.grains.omega[i], y.grains.omega[i]) << "grain " << i;
    ASSERT_EQ(x.grains.force[i], y.grains.force[i]) << "grain " << i;
  }
  ASSERT_EQ(x.pairs.size(), y.pairs.size());
  for (size_t p = 0; p < x.pairs.size(); ++p) {
    ASSERT_EQ(x.pairs[p].lo, y.pairs[p].lo);
    ASSERT_EQ(x.pairs[p].hi, y.pairs[p].hi);
    ASSERT_EQ(x.pairs[p].shear, y.pairs[p].shear);
  }
  ASSERT_EQ(x.surface_shear, y.surface_shear);
}

class Determinism : public ::testing::Test {
 protected:
  // One fill and one equilibrated state for all the tests of this suite.
  // A failure here must fail every test: an exception thrown out of SetUpTestSuite makes googletest
  // report the suite's tests as skipped, which CTest counts as passing.
  static void SetUpTestSuite() {
    dir = new TempDir();
    scene_path = flowing_scene(*dir);
    scene = Scene::from_file(scene_path);
    try {
      run_fill(scene, *dir / "fill.h5");
      run_equilibrate(scene, *dir / "fill.h5", *dir / "eq.h5");
    } catch (const std::exception& e) {
      setup_error = e.what();
    }
  }
  void SetUp() override { ASSERT_TRUE(setup_error.empty()) << "the suite's fill or equilibrate failed: " << setup_error; }
  static void TearDownTestSuite() { delete dir; }
  void TearDown() override {
    set_parallel_threshold(2000);
    set_adaptive_threads(true);
    omp_set_num_threads(2);
  }
  static inline TempDir* dir = nullptr;
  static inline std::string scene_path, setup_error;
  static inline Scene scene;
};

}  // namespace

TEST_F(Determinism, OneAndTwoThreadsGiveBitwiseEqualResults) {
  set_parallel_threshold(1);  // threads even on this small silo, or the test proves nothing
  set_adaptive_threads(false);  // and two of them on every step
  omp_set_num_threads(1);
  run_sample(scene, *dir / "eq.h5", *dir / "s1.h5", *dir / "f1.h5");
  omp_set_num_threads(2);
  run_sample(scene, *dir / "eq.h5", *dir / "s2.h5", *dir / "f2.h5");
  const State st = read_state(*dir / "s1.h5");
  ASSERT_GT(st.outflow_count, 0) << "the test silo must be flowing to be a test";
  expect_same_state(*dir / "s1.h5", *dir / "s2.h5");
}

// The pair pass sums each tile's pairs into the tile's grains and leaves a cross pair's reaction for its
// second grain to gather (NeighbourList::tile_grains). The suite's silo is one tile; this one is more
// than three, packed, so that cross pairs touch from the first step. Threads take whole tiles; the bits must not see how many, nor
// whether the step keeps every pair's force for a snapshot (Simulation::keep_pair_forces).
namespace {
// A wide silo's lattice, `spacing` apart (1: every grain touching its neighbours), moving (velocities
// up to `speed` / 2 d/tau), with friction everywhere: more than three of the pair pass's tiles.
Simulation::GrainState tiles_lattice(double speed, double spacing) {
  Simulation::GrainState lattice;
  uint64_t state = 12345;
  auto uniform = [&] {  // a fixed sequence in [-0.5, 0.5): the same start for every run
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53) - 0.5;
  };
  for (int row = 0; 0.5 + spacing * row < 39.5; ++row)
    for (int col = 0; spacing * col <= 58; ++col) {
      lattice.position.push_back({-29.0 + spacing * col, 0.5 + spacing * row, 0.6});
      lattice.velocity.push_back({speed * uniform(), speed * uniform(), 0.1 * uniform()});
      lattice.omega.push_back({uniform(), uniform(), uniform()});
      lattice.diameter.push_back(1.0);
    }
  return lattice;
}
// Its silo, the outlet to be opened and gravity strong: the lattice pours out within a few hundred
// steps, grains changing cells and partners and holding three and more contacts, whose order shows in
// the sums' last bits (two terms add alike in either order).
std::string pouring_text(const Simulation::GrainState& lattice) {
  std::string t = with(base_scene_text(), "width", "60");
  t = with(t, "exit_y", "-5");
  t = with(t, "top_y", "40");
  t = with(t, "gravity", "100.0");
  t = with(t, "count", std::to_string(lattice.position.size()));
  return with_mu(t, "front", "0.4");
}
Scene pouring_scene(const Simulation::GrainState& lattice) { return scene_from(pouring_text(lattice)); }
void expect_same_grains(const Simulation::GrainState& a, const Simulation::GrainState& b) {
  ASSERT_EQ(a.position.size(), b.position.size());
  for (size_t k = 0; k < a.position.size(); ++k) {
    ASSERT_EQ(a.position[k], b.position[k]) << "grain " << k;
    ASSERT_EQ(a.velocity[k], b.velocity[k]) << "grain " << k;
    ASSERT_EQ(a.omega[k], b.omega[k]) << "grain " << k;
    ASSERT_EQ(a.force[k], b.force[k]) << "grain " << k;
  }
}
}  // namespace

TEST(DeterminismTiles, ASiloOfManyTilesGivesTheSameBitsOnOneAndTwoThreads) {
  const Simulation::GrainState lattice = tiles_lattice(1.0, 1.0);
  const Scene sc = pouring_scene(lattice);
  ASSERT_GT((long)lattice.position.size(), 3 * NeighbourList::tile_grains) << "the test must span more than three tiles";
  auto run = [&](int threads, bool keep) {
    set_parallel_threshold(1);
    set_adaptive_threads(false);
    omp_set_num_threads(threads);
    Simulation sim(sc);
    sim.set_outlet_open(true);
    sim.keep_pair_forces(keep);
    sim.set_grains(lattice);
    sim.step(800);
    EXPECT_GT(sim.contact_count(), 1000) << "the lattice must be packed";
    return sim.grains_by_id();
  };
  const Simulation::GrainState one = run(1, false), two = run(2, false), kept = run(2, true);
  set_parallel_threshold(2000);
  set_adaptive_threads(true);
  omp_set_num_threads(2);
  expect_same_grains(one, two);
  expect_same_grains(two, kept);
}

// Where the CPU has AVX-512, the pair pass tests its listed pairs 8 at a time from its copy of the
// centres and radii (forces.cpp, Simulation::centre_radius_); elsewhere, and with the knob off, the
// portable loop tests them one at a time from the grains' own arrays. Both give the same bits: with
// friction, without it, and with the Hertzian law. So the copy is never stale (it is made at each
// rebuild and kept by the drift). On a CPU without AVX-512 both runs are the portable
// loop's, and the test says so.
TEST(DeterminismTiles, ThePairPassVectorTestGivesThePortableLoopsBits) {
  // Packed and polydisperse, its rows above y = 38 left out to make room for the last four grains.
  const Simulation::GrainState packed = tiles_lattice(1.0, 0.98);
  Simulation::GrainState lattice;
  for (size_t k = 0; k < packed.position.size(); ++k)
    if (packed.position[k].y() < 38) {
      lattice.position.push_back(packed.position[k]);
      lattice.velocity.push_back(packed.velocity[k]);
      lattice.omega.push_back(packed.omega[k]);
      lattice.diameter.push_back(0.98 + 0.002 * double(k % 11));
    }
  // And two pairs that touch across the periodic box (exit_y -5, top_y 40), its minimum image both ways:
  // one below the outlet, its partner at the top (ids in either order).
  for (const auto& [x, y] : {std::pair{-0.5, -4.58}, {-0.5, 39.45}, {0.5, 39.45}, {0.5, -4.58}}) {
    lattice.position.push_back({x, y, 0.6});
    lattice.velocity.push_back(Vec3::Zero());
    lattice.omega.push_back({0, 0, 1});
    lattice.diameter.push_back(1.0);
  }
  const std::string text = pouring_text(lattice);
  const Scene frictional = scene_from(text), frictionless = scene_from(with(text, "mu", "0.0")),
              hertz = scene_from(with(text, "k_n", "1.0e6\n  law: hertz_history\n  impact_speed: 1.0"));
  core_settings().vector_pair_test = true;
  std::printf("[measured] the pair test on this CPU: %s\n", pair_test_copy());
  for (const auto& [name, sc] : {std::pair{"frictional", frictional}, {"frictionless", frictionless}, {"hertz", hertz}}) {
    auto run = [&](bool vector_test) {
      core_settings().vector_pair_test = vector_test;
      Simulation sim(sc);
      sim.set_outlet_open(true);
      sim.set_grains(lattice);
      long contacts = 0;
      for (int s = 0; s < 8; ++s) sim.step(100), contacts += sim.contact_count();
      core_settings().vector_pair_test = true;
      return std::make_tuple(sim.grains_by_id(), contacts, sim.neighbour_rebuilds());
    };
    const auto [on, on_contacts, on_builds] = run(true);
    const auto [off, off_contacts, off_builds] = run(false);
    SCOPED_TRACE(name);
    EXPECT_GT(on_contacts, 8 * 1000) << "the lattice must be packed";
    EXPECT_GE(on_builds, 3) << "the lists must be built again during the run (the copy made anew)";
    EXPECT_EQ(on_contacts, off_contacts);
    expect_same_grains(on, off);
  }
}

// The sums' order follows the memory order, which the lists' builds set (grains sorted by cell), so a
// continued run must build its lists where the run that did not stop last built them: the state keeps
// those positions (grains/reference_position). Stopped between builds and continued through a file,
// the run is the one that did not stop, bit for bit.
TEST(DeterminismTiles, AContinuedRunOfManyTilesIsTheRunThatDidNotStop) {
  const Simulation::GrainState lattice = tiles_lattice(1.0, 1.0);
  const Scene sc = pouring_scene(lattice);
  ASSERT_GT((long)lattice.position.size(), 3 * NeighbourList::tile_grains) << "the test must span more than three tiles";
  Simulation whole(sc);
  whole.set_outlet_open(true);
  whole.set_grains(lattice);
  whole.step(1600);
  Simulation first(sc);
  first.set_outlet_open(true);
  first.set_grains(lattice);
  first.step(800);
  const long builds = first.neighbour_rebuilds();
  char tmpl[] = "/tmp/silo-tiles-XXXXXX";
  const std::string dir = mkdtemp(tmpl), path = dir + "/state.h5";
  write_state(path, first, "sample", Rng(1));
  Simulation rest = resume(sc, read_state(path), path);
  std::filesystem::remove_all(dir);
  rest.step(800);
  std::printf("[measured] neighbour builds: %ld in the first 800 steps, %ld in 1600\n", builds, whole.neighbour_rebuilds());
  ASSERT_GE(builds, 2) << "the lists must have been built again before the stop, or the test proves nothing";
  ASSERT_GT(whole.neighbour_rebuilds(), builds) << "and again after it";
  expect_same_grains(whole.grains_by_id(), rest.grains_by_id());
}

TEST_F(Determinism, StopAndContinueEqualsOneLongRun) {
  Scene longer = scene;
  longer.sample.frames = 2 * scene.sample.frames;
  run_sample(longer, *dir / "eq.h5", *dir / "long.h5", *dir / "flong.h5");
  run_sample(scene, *dir / "eq.h5", *dir / "a.h5", *dir / "fa.h5");
  run_sample(scene, *dir / "a.h5", *dir / "b.h5", *dir / "fb.h5");
  expect_same_state(*dir / "long.h5", *dir / "b.h5");
}

TEST_F(Determinism, SameSeedSameFill) {
  run_fill(scene, *dir / "fill2.h5");
  expect_same_state(*dir / "fill.h5", *dir / "fill2.h5");
}

TEST_F(Determinism, SwitchingThreadCountsBetweenStepsGivesTheSameBits) {
  // What the thread governor does on a busy machine: 1 and 2 threads alternating every few steps.
  set_parallel_threshold(1);
  set_adaptive_threads(false);
  omp_set_num_threads(1);
  const std::string eq = *dir / "eq.h5";
  const State st = read_state(eq);
  Simulation steady = resume(scene, st, eq), switching = resume(scene, st, eq);
  steady.step(300);
  for (int k = 0; k < 30; ++k) {
    omp_set_num_threads(k % 2 ? 2 : 1);
    switching.step(10);
    ASSERT_EQ(omp_get_max_threads(), k % 2 ? 2 : 1) << "a fixed thread count is the caller's";
  }
  omp_set_num_threads(2);
  const auto a = steady.grains_by_id(), b = switching.grains_by_id();
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.omega, b.omega);
  EXPECT_EQ(steady.outflow_count(), switching.outflow_count());
}

TEST_F(Determinism, AVibratingBaseContinuesAndThreadsBitForBit) {
  // The base's phase is the scene's clock (step x dt), so a continued run meets it where one long run
  // does; the moving pass is thread-independent like every other.
  std::string t;
  {
    std::ifstream in(scene_path);
    t.assign(std::istreambuf_iterator<char>(in), {});
  }
  const Scene vib = scene_from(with_surface(t, "base", "mu: 0.4, motion: {amplitude: 0.02, frequency: 3.0}"));
  ASSERT_TRUE(vib.surfaces.back().motion.moving());
  run_fill(vib, *dir / "vfill.h5");
  run_equilibrate(vib, *dir / "vfill.h5", *dir / "veq.h5");
  Scene longer = vib;
  longer.sample.frames = 2 * vib.sample.frames;
  run_sample(longer, *dir / "veq.h5", *dir / "vlong.h5", *dir / "vflong.h5");
  run_sample(vib, *dir / "veq.h5", *dir / "va.h5", *dir / "vfa.h5");
  run_sample(vib, *dir / "va.h5", *dir / "vb.h5", *dir / "vfb.h5");
  expect_same_state(*dir / "vlong.h5", *dir / "vb.h5");
  set_parallel_threshold(1);
  set_adaptive_threads(false);
  omp_set_num_threads(1);
  run_sample(vib, *dir / "veq.h5", *dir / "v1.h5", *dir / "vf1.h5");
  omp_set_num_threads(2);
  run_sample(vib, *dir / "veq.h5", *dir / "v2.h5", *dir / "vf2.h5");
  expect_same_state(*dir / "v1.h5", *dir / "v2.h5");
  // and the vibration changed the flow: not the still base's state
  run_sample(scene, *dir / "eq.h5", *dir / "still.h5", *dir / "fstill.h5");
  EXPECT_NE(read_state(*dir / "v1.h5").grains.position[0], read_state(*dir / "still.h5").grains.position[0]);
}
