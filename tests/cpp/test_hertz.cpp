// The Hertzian law (law/hertz_history.hpp, LAMMPS's gran/hertz/history) against Hertz's analytic
// contact and against a numerically integrated reference (label `physics`).
//
// Units: d, rho, g. A head-on collision at relative speed v of bodies of effective mass m_e and
// radius R_e under F_n = sqrt(delta R_e) (k_n delta - m_e gamma_n v_n): undamped, Hertz's contact
// time t_c = 2 (2/5) B(2/5, 1/2) delta_max / v, delta_max = (15 m_e v^2 / (16 E* sqrt(R_e)))^(2/5),
// E* = 3 k_n / 4 (t_c ~ 2.87 (m_e^2 / (R_e E*^2 v))^(1/5)), restitution 1; damped, the reference is
// the same equation of motion integrated here by another method (semi-implicit Euler, 2e6 steps).
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>

#include "fixture.hpp"
#include "law/laws.hpp"

using namespace silo;
using namespace silo::test;

namespace {

const bool one_thread = (omp_set_num_threads(1), true);

constexpr double kn = 1.0e6;
double mass_of(double d) { return M_PI / 6 * d * d * d; }

// Hertz's undamped contact time, from the formula (not from the law's code).
double hertz_time(double m_e, double R_e, double v) {
  const double E = 0.75 * kn;
  const double delta_max = std::pow(15 * m_e * v * v / (16 * E * std::sqrt(R_e)), 0.4);
  const double B = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  return 2 * 0.4 * B * delta_max / v;
}

// The reference: m_e x'' = -sqrt(x R_e) (k_n x + m_e gamma_n x') from x = 0, x' = v, by semi-implicit
// Euler (the velocity first) with 2e6 steps over the undamped time; {contact time, restitution}.
std::pair<double, double> reference(double m_e, double R_e, double v, double gamma_n) {
  const double h = hertz_time(m_e, R_e, v) / 2e6;
  double x = 0, u = v, t = 0;
  for (;;) {
    const double a = -std::sqrt(std::max(x, 0.0) * R_e) * (kn * x + m_e * gamma_n * u) / m_e;
    const double u1 = u + h * a, x1 = x + h * u1;
    if (x1 <= 0 && t > 0) {
      const double f = x / (x - x1);
      return {t + f * h, -(u + f * (u1 - u)) / v};
    }
    x = x1, u = u1, t += h;
  }
}

// The base scene with the Hertzian law for the grains and every surface (they take contact:'s law).
Scene hertz_scene(double gamma_n, double impact_speed, double dt = 1e-6) {
  std::string t = base_scene_text();
  t = with(t, "k_n", "1.0e6\n  law: hertz_history\n  impact_speed: " + std::to_string(impact_speed));
  t = with(t, "gamma_n", std::to_string(gamma_n));
  t = with(t, "gravity", "0");
  t = with(t, "dt", std::to_string(dt));
  return scene_from(t);
}

// Steps until a contact has begun and ended; the steps in contact.
long contact_steps(Simulation& sim) {
  long in = 0;
  bool started = false;
  for (long s = 0; s < 2000000; ++s) {
    sim.step(1);
    if (sim.contact_count() > 0) started = true, ++in;
    else if (started) return in;
  }
  ADD_FAILURE() << "no complete contact";
  return in;
}

struct Measured {
  double tc, e;
};

// Two equal grains of d = 1 head-on at relative speed v.
Measured pair_bounce(double gamma_n, double v) {
  Simulation sim(hertz_scene(gamma_n, v));
  const double gap = 1e-3;
  sim.set_grains(grains({{{-0.5 - 0.5 * gap, 10, 0.6}, {0.5 * v, 0, 0}, Vec3::Zero(), 1.0},
                         {{0.5 + 0.5 * gap, 10, 0.6}, {-0.5 * v, 0, 0}, Vec3::Zero(), 1.0}}));
  const long steps = contact_steps(sim);
  const auto g = sim.grains_by_id();
  return {steps * sim.scene().integration.dt, (g.velocity[1].x() - g.velocity[0].x()) / v};
}

}  // namespace

TEST(Hertz, LawsUndampedCollisionIsHertzs) {
  // The law's own numerical collision against the formula, for a pair and a grain on a wall.
  for (double v : {0.3, 1.0, 4.0})
    for (const Impact& i : {Impact{0.5 * mass_of(1), 0.25}, Impact{mass_of(1), 0.5}}) {
      const HertzHistory law{kn, 0, 0, 0, 0, v};
      const double tc = hertz_time(i.m_e, i.R_e, v);
      EXPECT_NEAR(law.collision_time(i), tc, 1e-6 * tc);
      EXPECT_NEAR(law.undamped_collision_time(i), tc, 1e-12 * tc);
      EXPECT_NEAR(law.restitution(i), 1.0, 1e-6);
      // The textbook constant: t_c = 2.87 (m_e^2 / (R_e E*^2 v))^(1/5).
      EXPECT_NEAR(tc / std::pow(i.m_e * i.m_e / (i.R_e * 0.5625 * kn * kn * v), 0.2), 2.87, 0.005);
    }
}

TEST(Hertz, LawsDampedCollisionIsTheIntegratedReference) {
  for (double gamma_n : {50.0, 200.0, 1000.0})
    for (double v : {0.3, 2.0}) {
      const Impact i{0.5 * mass_of(1), 0.25};
      const HertzHistory law{kn, gamma_n, 0, 0, 0, v};
      const auto [tc, e] = reference(i.m_e, i.R_e, v, gamma_n);
      std::printf("[measured] gamma_n %g, v %g: law t_c %.8e e_n %.8f; reference %.8e %.8f\n", gamma_n, v,
                  law.collision_time(i), law.restitution(i), tc, e);
      EXPECT_NEAR(law.collision_time(i), tc, 1e-5 * tc);
      EXPECT_NEAR(law.restitution(i), e, 1e-5);
      EXPECT_LT(e, 1.0);
    }
}

TEST(Hertz, HeadOnPairUndampedIsHertzsContact) {
  const double v = 2.0, m_e = 0.5 * mass_of(1), R_e = 0.25, tc = hertz_time(m_e, R_e, v);
  const Measured b = pair_bounce(0.0, v);
  std::printf("[measured] undamped pair at v = %g: t_c %.6e (Hertz %.6e, %+.3f%%), e_n %.6f\n", v, b.tc, tc,
              100 * (b.tc / tc - 1), b.e);
  EXPECT_NEAR(b.tc, tc, 2e-6 + 1e-3 * tc);  // counted in whole steps of 1e-6 (t_c ~ 1e-2)
  EXPECT_NEAR(b.e, 1.0, 1e-4);               // energy conserved to the integrator's error
}

TEST(Hertz, HeadOnPairDampedIsTheReference) {
  const double v = 2.0, m_e = 0.5 * mass_of(1), R_e = 0.25;
  for (double gamma_n : {200.0, 1000.0}) {
    const auto [tc, e] = reference(m_e, R_e, v, gamma_n);
    const Measured b = pair_bounce(gamma_n, v);
    std::printf("[measured] damped pair gamma_n %g: t_c %.6e (reference %.6e), e_n %.6f (reference %.6f)\n", gamma_n,
                b.tc, tc, b.e, e);
    EXPECT_NEAR(b.tc, tc, 2e-6 + 1e-3 * tc);
    EXPECT_NEAR(b.e, e, 1e-3 * e);
  }
}

TEST(Hertz, HeadOnBaseUsesTheGrainsRadius) {
  // A grain of d = 1 onto the base (a plane: R_e = R, m_e = m), away from the aperture.
  const double v = 1.0, m = mass_of(1), R = 0.5, tc = hertz_time(m, R, v);
  Simulation sim(hertz_scene(0.0, v));
  sim.set_grains(grains({{{3.0, R + 1e-3, 0.6}, {0, -v, 0}, Vec3::Zero(), 1.0}}));
  const long steps = contact_steps(sim);
  const double measured = steps * sim.scene().integration.dt;
  std::printf("[measured] base: t_c %.6e (Hertz with R_e = R %.6e; with R_e = R/2 it would be %.6e)\n", measured, tc,
              hertz_time(m, 0.5 * R, v));
  EXPECT_NEAR(measured, tc, 2e-6 + 1e-3 * tc);
  EXPECT_NEAR(sim.grains_by_id().velocity[0].y(), v, 1e-4);
}

TEST(Hertz, SceneChecksTheTimeStepAtTheImpactSpeed) {
  // The stiffest collision at impact_speed: faster impacts are shorter (t_c ~ v^-1/5).
  const Scene slow = hertz_scene(200, 0.5), fast = hertz_scene(200, 20);
  EXPECT_GT(slow.stiffest_collision_time(), fast.stiffest_collision_time());
  // The shortest is grain-grain at diameter_min (t_c ~ (m_e^2 / R_e)^(1/5): m/2 and R/2 against m and R).
  const Impact i{0.5 * mass_of(0.9), 0.225};
  EXPECT_EQ(fast.stiffest_collision().between, "grain-grain");
  const HertzHistory law{kn, 200, 285714.2857142857, 200, 0.4, 20};
  EXPECT_DOUBLE_EQ(fast.stiffest_collision_time(), law.collision_time(i));
  // impact_speed is the law's key: required, positive.
  std::string t = with(base_scene_text(), "k_n", "1.0e6\n  law: hertz_history");
  EXPECT_NE(parse_error(t).find("contact.impact_speed: missing key"), std::string::npos) << parse_error(t);
  t = with(base_scene_text(), "k_n", "1.0e6\n  law: hertz_history\n  impact_speed: 0");
  EXPECT_NE(parse_error(t).find("contact.impact_speed: expected a positive number"), std::string::npos) << parse_error(t);
}
