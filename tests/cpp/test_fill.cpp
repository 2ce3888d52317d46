// When a fill is at rest (issue 21, item 6). A fill's residual energy, where it plateaus, is spin: a grain
// held between two others spins about the line of their contact normals, which Eqs. (1)-(2) never
// resist. The fill is at rest when its total kinetic energy falls below fill.kinetic_energy_per_grain
// (as always), or, once the energy has stopped falling, when the translation is at rest: translational
// energy per grain below the same threshold and no grain faster than fill.max_grain_speed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fixture.hpp"
#include "stages/stages.hpp"
#include "io/state_io.hpp"
#include "shell.hpp"

using namespace silo;
using namespace silo::test;
namespace fs = std::filesystem;

namespace {

// The 150-grain silo of test_determinism.cpp with seed 29, a fill that keeps its energy as spin. Which
// seeds do is the realization's, so it follows the summation order: the fixture's seed 7 kept 7.6e-5 per
// grain from t ~ 80 to fill.max_time (200), nearly all of it one grain's spin, until the pair pass summed
// by tiles (NeighbourList::tile_grains); since then seeds 6, 29, 30, 36 and 40 of 1-40 keep 2.4e-5 to
// 3.6e-4 as spin at rest, and 29 (8.1e-5) is the one most like the old seed 7 (measured).
std::string spinning_scene() {
  std::string t = base_scene_text();
  t = with(t, "seed", "29");
  t = with(t, "count", "150");
  t = with(t, "top_y", "25");
  t = with_mu(t, "front", "0.4");
  return t + obstacle_block(3.0, 2.0);
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "silo-fill-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

struct Energies {
  double translational, rotational, fastest;
};
Energies energies_of(const State& st) {
  Energies e{0, 0, 0};
  for (size_t i = 0; i < st.grains.position.size(); ++i) {
    const double d = st.grains.diameter[i], m = grain_mass(d, st.scene.grains.density);
    e.translational += 0.5 * m * st.grains.velocity[i].squaredNorm();
    e.rotational += 0.5 * (0.1 * m * d * d) * st.grains.omega[i].squaredNorm();  // I = (2/5) m (d/2)^2
    e.fastest = std::max(e.fastest, st.grains.velocity[i].norm());
  }
  const double n = (double)st.grains.position.size();
  return {e.translational / n, e.rotational / n, e.fastest};
}


}  // namespace

// The diagnosis, as physics: a grain resting on another, spinning about their contact normal (the
// vertical), keeps its spin: the contact point's relative velocity omega x (-R n) is zero, so the
// tangential spring never stretches. Spin about any other axis is damped by the same contact.
TEST(FillRest, SpinAboutAContactNormalIsNeverDamped) {
  auto run = [](const Vec3& omega) {
    Simulation sim(scene_from(with(base_scene_text(), "count", "2")));
    // Two grains of d = 1 stacked on the base at their resting overlaps (m g / k_n and 2 m g / k_n).
    const double m = grain_mass(1.0, 1.0), k = 1e6;
    const double y0 = 0.5 - 2 * m / k, y1 = y0 + 1.0 - m / k;
    sim.set_grains(grains({{{0.5 + 4, y0, 0.6}, Vec3::Zero(), Vec3::Zero(), 1.0},
                           {{0.5 + 4, y1, 0.6}, Vec3::Zero(), omega, 1.0}}));
    sim.step(20000);  // 2 time units: the damped case loses its spin within a few collision times
    return sim.grains_by_id().omega[1];
  };
  const Vec3 about_normal = run(Vec3(0, 1, 0)), across = run(Vec3(1, 0, 0));
  std::printf("[measured] spin 1 about the contact normal after 2 time units: %.15g; about x: %.3g\n", about_normal.y(),
              across.norm());
  EXPECT_EQ(about_normal.y(), 1.0);  // exactly: no torque about the normal, ever
  EXPECT_EQ(about_normal.x(), 0.0);
  EXPECT_EQ(about_normal.z(), 0.0);
  EXPECT_LT(across.norm(), 0.5);  // a roll on the lower grain: rubbed away (friction), not kept
}

// The spinning fill rests (at t = 15.55: measured), with its translation at rest, the energy it keeps
// nearly all spin; such a fill used to run to fill.max_time and fail.
TEST(FillRest, ASpinningFillRestsOnceItsEnergyStopsFalling) {
  TempDir dir;
  const Scene sc = Scene::from_yaml(spinning_scene(), "spinning.yaml");
  const FillReport r = run_fill(sc, dir / "fill.h5");
  EXPECT_LT(r.simulated_time, 40.0);
  const State st = read_state(dir / "fill.h5");
  const Energies e = energies_of(st);
  std::printf("[measured] spinning fill at rest at t = %g: translational %.3g, rotational %.3g per grain, fastest %.3g\n",
              r.simulated_time, e.translational, e.rotational, e.fastest);
  EXPECT_LT(e.translational, sc.fill.kinetic_energy_per_grain);
  EXPECT_LT(e.fastest, sc.fill.max_grain_speed);
  // Not at rest by the total energy: the spin is what kept it from resting before.
  EXPECT_GT(e.translational + e.rotational, sc.fill.kinetic_energy_per_grain);
  EXPECT_GT(e.rotational, 10 * e.translational);
}

// A fill that rests by its total energy stops where it always did: the new path needs a plateau, and
// a settling packing's energy falls. Steps measured with the binary before this criterion (7c28ed9):
// the 150-grain silo with seed 8 (test_determinism's fill) and the CI scene's smooth system; the first
// measured again when the pair pass came to sum by tiles (its realization follows the summation order),
// the fill resting by its total energy ("kinetic energy per grain ... < fill.kinetic_energy_per_grain").
TEST(FillRest, FillsThatRestedBeforeStopAtTheSameStep) {
  TempDir dir;
  std::string t = with(spinning_scene(), "seed", "8");
  EXPECT_EQ(run_fill(Scene::from_yaml(t, "seed8.yaml"), dir / "a.h5").steps, 112500);
  std::string b = with(with(base_scene_text(), "count", "20"), "kinetic_energy_per_grain", "1.0e-3");
  EXPECT_EQ(run_fill(Scene::from_yaml(b, "faults.yaml"), dir / "b.h5").steps, 68000);
}

// A fill whose energy stops falling while its translation is not at rest ends early, naming the bound
// it misses and what carries the energy, instead of running to fill.max_time. Here the bound on the
// fastest grain is set below any motion a packing has.
TEST(FillRest, AFillThatCannotRestEndsEarlyWithItsCause) {
  TempDir dir;
  std::string t = spinning_scene();
  t.replace(t.find("  max_time: 200\n"), 16, "  max_time: 200\n  max_grain_speed: 1.0e-9\n");
  std::ofstream(dir / "scene.yaml") << t;
  const Result r = sh(std::string(SILO_BINARY) + " fill --scene " + (dir / "scene.yaml") + " --out " + (dir / "fill.h5"));
  EXPECT_EQ(r.status, 1) << r.output;
  const std::string line = r.output.substr(r.output.rfind("silo: run failed: "));
  EXPECT_TRUE(contains(line, "silo: run failed: " + (dir / "scene.yaml") + ": fill.max_grain_speed: the packing's kinetic "
                             "energy has stopped falling at "))
      << line;
  EXPECT_TRUE(contains(line, "and its translation is not at rest: ")) << line;
  EXPECT_TRUE(contains(line, "% of it spin, translational energy per grain ")) << line;
  EXPECT_TRUE(contains(line, "(fill.max_grain_speed 1e-09); grain 149 at (")) << line;
  EXPECT_TRUE(contains(line, "; the fill would run to fill.max_time")) << line;
  // Early: by t = 22.6 (measured), not at 200.
  const size_t at = line.find("by t = ");
  ASSERT_NE(at, std::string::npos) << line;
  EXPECT_LT(std::stod(line.substr(at + 7)), 60.0) << line;
  EXPECT_FALSE(fs::exists(dir / "fill.h5"));
}

TEST(FillRest, TheSpeedBoundIsOptionalAndPositive) {
  EXPECT_EQ(scene_from(base_scene_text()).fill.max_grain_speed, 0.1);
  const std::string t = with(base_scene_text(), "max_time", "200\n  max_grain_speed: 0");
  EXPECT_TRUE(contains(parse_error(t), "bad.yaml: fill.max_grain_speed: expected a positive number, got 0")) << parse_error(t);
  EXPECT_EQ(scene_from(with(base_scene_text(), "max_time", "200\n  max_grain_speed: 0.02")).fill.max_grain_speed, 0.02);
}
