// A vibrating base (surfaces.base.motion: u(t) = A sin(2 pi f t) along its normal) against the
// analytic results of a grain on a vibrating plate (label `physics`). Gamma = A (2 pi f)^2 / g:
// below 1 the plate never pulls away faster than gravity, and a grain resting on it stays in contact;
// above 1 it leaves the plate where the plate's acceleration first reaches -g (sin(2 pi f t0) = 1 /
// Gamma) and flies freely until the plate meets it again: y_p(t0) + v_p(t0) s - g s^2 / 2 = y_p(t0 + s).
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>

#include "fixture.hpp"

using namespace silo;
using namespace silo::test;

namespace {

const bool one_thread = (omp_set_num_threads(1), true);

constexpr double kn = 1.0e6;
double mass_of(double d) { return M_PI / 6 * d * d * d; }

Scene vibrating(double A, double f, double dt = 1e-5) {
  std::string t = with_surface(base_scene_text(), "base", "mu: 0.4, motion: {amplitude: " + std::to_string(A) +
                                                              ", frequency: " + std::to_string(f) + "}");
  t = with(t, "dt", std::to_string(dt));
  return scene_from(t);
}

// A grain of d = 1 on the plate, away from the aperture (|x| < 2), co-moving with it at t = 0 (plate
// at rest height, rising at 2 pi f A), its weight on the spring.
Simulation::GrainState on_plate(double A, double f) {
  const double R = 0.5, g = 1.0;
  return grains({{{3.0, R - mass_of(1) * g / kn, 0.6}, {0, 2 * M_PI * f * A, 0}, Vec3::Zero(), 1.0}});
}

// The free flight's end s after lift-off at t0: the first root of y_grain - y_plate (bisection after
// a scan in steps of 1e-4 periods, from 1e-3 periods on: the gap grows as s^3 at first, and nearer 0
// it is rounding).
double flight_time(double A, double f, double t0) {
  const double w = 2 * M_PI * f, g = 1.0;
  const double y0 = A * std::sin(w * t0), v0 = A * w * std::cos(w * t0);
  auto gap = [&](double s) { return y0 + v0 * s - 0.5 * g * s * s - A * std::sin(w * (t0 + s)); };
  double a = 1e-3 / f, b = a;
  while (gap(b) > 0) a = b, b += 1e-4 / f;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (gap(m) > 0 ? a : b) = m;
  }
  return 0.5 * (a + b);
}

}  // namespace

TEST(Vibration, BelowGammaOneTheGrainStaysInContact) {
  const double A = 0.01, f = std::sqrt(0.8 / A) / (2 * M_PI);  // Gamma = 0.8
  Simulation sim(vibrating(A, f));
  sim.set_grains(on_plate(A, f));
  const long steps = (long)std::lround(3 / f / 1e-5);  // three periods
  long apart = 0;
  double lowest = INFINITY, highest = -INFINITY;
  for (long s = 0; s < steps; ++s) {
    sim.step(1);
    apart += sim.contact_count() == 0;
    const double y = sim.grains_by_id().position[0].y();
    lowest = std::min(lowest, y), highest = std::max(highest, y);
  }
  std::printf("[measured] Gamma 0.8: %ld of %ld steps apart; the grain rode from %.5f to %.5f (plate +-%.3f)\n", apart,
              steps, lowest, highest, A);
  EXPECT_EQ(apart, 0);
  EXPECT_NEAR(highest - lowest, 2 * A, 0.05 * A);  // it rides the plate's full stroke
}

TEST(Vibration, AboveGammaOneTheGrainLeavesWhereThePlatesAccelerationIsMinusG) {
  for (double Gamma : {1.2, 2.0, 3.0}) {
    const double A = 0.01, w = std::sqrt(Gamma / A), f = w / (2 * M_PI), dt = 1e-5;
    Simulation sim(vibrating(A, f, dt));
    sim.set_grains(on_plate(A, f));
    long lift = -1, land = -1;
    for (long s = 1; s <= (long)(2 / f / dt) && land < 0; ++s) {
      sim.step(1);
      if (lift < 0 && sim.contact_count() == 0) lift = s;
      if (lift >= 0 && land < 0 && sim.contact_count() > 0) land = s;
    }
    ASSERT_GE(lift, 0) << "Gamma " << Gamma << ": never left the plate";
    ASSERT_GE(land, 0) << "Gamma " << Gamma << ": never landed";
    const double t0 = std::asin(1 / Gamma) / w, flight = flight_time(A, f, t0);
    const double period = 1 / f, measured_t0 = lift * dt, measured_flight = (land - lift) * dt;
    std::printf("[measured] Gamma %.1f: lift-off at %.5f (analytic %.5f, %.4f periods), flight %.5f (analytic %.5f, %+.2f%%)\n",
                Gamma, measured_t0, t0, (measured_t0 - t0) / period, measured_flight, flight,
                100 * (measured_flight / flight - 1));
    // The stiff contact (its own period 2 pi sqrt(m / k_n) ~ 5e-3 of the plate's) lets go within 1 %
    // of a period of the rigid plate's instant.
    EXPECT_NEAR(measured_t0, t0, 0.01 * period);
    EXPECT_NEAR(measured_flight, flight, 0.02 * flight);
  }
}

TEST(Vibration, AStillBaseIsTodaysBaseBitForBit) {
  // amplitude 0: no motion, the folded per-grain visit, the same bits as a scene without the key.
  const std::string plain = base_scene_text();
  const std::string still = with_surface(plain, "base", "mu: 0.4, motion: {amplitude: 0, frequency: 5}");
  Simulation a(scene_from(plain)), b(scene_from(still));
  EXPECT_EQ(a.effects().describe(), b.effects().describe());
  const auto start = grains({{{3.0, 0.7, 0.6}, {0.3, -1, 0.1}, {1, 2, 3}, 1.0}, {{-3.0, 0.9, 0.5}, {0, -2, 0}, Vec3::Zero(), 0.95}});
  a.set_grains(start), b.set_grains(start);
  a.step(20000), b.step(20000);
  const auto ga = a.grains_by_id(), gb = b.grains_by_id();
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(ga.position[i], gb.position[i]);
    EXPECT_EQ(ga.velocity[i], gb.velocity[i]);
    EXPECT_EQ(ga.omega[i], gb.omega[i]);
  }
}

TEST(Vibration, RefusalsNameTheKey) {
  const std::string front = with_surface(base_scene_text(), "front", "mu: 0.0, motion: {amplitude: 0.1, frequency: 5}");
  EXPECT_NE(parse_error(front).find("surfaces.front.motion: only the base moves"), std::string::npos) << parse_error(front);
  const std::string no_f = with_surface(base_scene_text(), "base", "mu: 0.4, motion: {amplitude: 0.1}");
  EXPECT_NE(parse_error(no_f).find("surfaces.base.motion.frequency: missing key"), std::string::npos) << parse_error(no_f);
  const std::string neg = with_surface(base_scene_text(), "base", "mu: 0.4, motion: {amplitude: -1, frequency: 5}");
  EXPECT_NE(parse_error(neg).find("surfaces.base.motion.amplitude: expected a number >= 0"), std::string::npos)
      << parse_error(neg);
}
