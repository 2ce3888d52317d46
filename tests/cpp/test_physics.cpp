// The physics of the solver against analytic results (label `physics`).
//
// Units: d, rho, g (reproduction notes). Every test compares a measured number with a formula and a
// tolerance stated next to it; the measured values are printed ("[measured] ...") for the record.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <random>

#include "law/contact_law.hpp"
#include "fixture.hpp"
#include "geometry/obstacle.hpp"
#include "stages/stages.hpp"

using namespace silo;
using namespace silo::test;

namespace {

// These scenes hold one to five grains: threads only add synchronisation (and, on a loaded machine,
// a great deal of waiting), so the physics tests run on one. Thread-count independence is the
// determinism suite's job.
const bool one_thread = (omp_set_num_threads(1), true);

constexpr double kn = 1e6, gn = 200, kt = 2e6 / 7, gt = 200, mu = 0.4;

double mass_of(double d) { return M_PI / 6 * d * d * d; }  // rho = 1, independent of grain_mass()

// Analytic contact time and restitution of Eq. (1) for effective mass m_e (reproduction notes).
double tc_of(double m_e) { return M_PI / std::sqrt(kn / m_e - 0.25 * gn * gn); }
double en_of(double m_e) { return std::exp(-0.5 * gn * tc_of(m_e)); }

// The base scene with a few edits, parsed.
Scene make_scene(std::initializer_list<std::pair<const char*, std::string>> edits, const std::string& extra = "") {
  std::string t = base_scene_text();
  for (auto& [k, v] : edits) t = edited(t, k, v);
  return scene_from(t + extra);
}

Vec3 contact_force_of(const Simulation& sim, size_t id, double gravity) {
  const auto s = sim.grains_by_id();
  const double m = mass_of(s.diameter[id]);
  return s.force[id] + Vec3(0, m * gravity, 0);  // total force minus gravity
}

struct Bounce {
  double tc;  // measured contact time
  double e;   // measured normal restitution
  long contact_steps;
  double max_overlap;
};

// Steps `sim` until a contact has begun and ended (contact_count() > 0, then 0 again) and measures the
// contact time from the number of steps in contact. `v_normal(sim)` gives the normal approach velocity
// (positive while approaching); restitution = -v_normal(after) / v_normal(before).
template <class VN>
Bounce bounce(Simulation& sim, VN v_normal, long max_steps = 200000) {
  const double dt = sim.scene().integration.dt;
  const double v0 = v_normal(sim);
  long s = 0, in_contact = 0;
  bool started = false;
  double worst = 0;
  for (; s < max_steps; ++s) {
    sim.step(1);
    if (sim.contact_count() > 0) {
      started = true;
      ++in_contact;
      worst = std::max(worst, sim.max_overlap());
    } else if (started) {
      break;
    }
  }
  EXPECT_TRUE(started && s < max_steps) << "no complete contact within " << max_steps << " steps";
  return {in_contact * dt, -v_normal(sim) / v0, in_contact, worst};
}

// --- Head-on collisions: restitution and contact time -------------------------------------------

// Scene for collisions resolved at dt = 1e-6: the paper's t_c ~ 1.6e-3 spans 1600 steps, so the
// contact time, counted in whole steps, is known to 1e-6 / 1.4e-3 < 0.1 %, and the velocity-Verlet
// lag of the dashpot (a relative error ~ gamma_n dt = 2e-4) is far below the 1 % tolerance.
Scene collision_scene() { return make_scene({{"gravity", "0"}, {"dt", "1.0e-6"}}); }

void head_on_pair(double d1, double d2) {
  Simulation sim(collision_scene());
  const double R1 = 0.5 * d1, R2 = 0.5 * d2, gap = 1e-3;
  const double x1 = -0.5 * (R1 + R2 + gap), x2 = 0.5 * (R1 + R2 + gap);
  sim.set_grains(grains({{{x1, 10, 0.6}, {1, 0, 0}, Vec3::Zero(), d1}, {{x2, 10, 0.6}, {-1, 0, 0}, Vec3::Zero(), d2}}));
  const double m1 = mass_of(d1), m2 = mass_of(d2), m_e = m1 * m2 / (m1 + m2);
  auto vn = [](const Simulation& s) {
    const auto g = s.grains_by_id();
    return g.velocity[0].x() - g.velocity[1].x();
  };
  const Bounce b = bounce(sim, vn);
  const double tc = tc_of(m_e), e = en_of(m_e);
  std::printf("[measured] pair d=%.2f,%.2f: t_c %.6e (analytic %.6e, %+.3f%%), e_n %.6f (analytic %.6f, %+.3f%%)\n", d1,
              d2, b.tc, tc, 100 * (b.tc / tc - 1), b.e, e, 100 * (b.e / e - 1));
  EXPECT_NEAR(b.tc, tc, 0.01 * tc);
  EXPECT_NEAR(b.e, e, 0.01 * e);
  // Momentum is conserved exactly up to round-off (pair forces are equal and opposite).
  const auto g = sim.grains_by_id();
  const double p = m1 * g.velocity[0].x() + m2 * g.velocity[1].x(), p0 = m1 - m2;
  EXPECT_NEAR(p, p0, 1e-12);
  // The head-on contact creates no transverse motion or spin.
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(g.velocity[i].y(), 0.0);
    EXPECT_EQ(g.velocity[i].z(), 0.0);
    EXPECT_LT(g.omega[i].norm(), 1e-12);
  }
}

TEST(Collision, HeadOnEqualGrains) {
  // For d = 1: t_c = 1.61e-3 and e_n = 0.851 (reproduction notes).
  EXPECT_NEAR(tc_of(0.5 * mass_of(1)), 1.61e-3, 0.005e-3);
  EXPECT_NEAR(en_of(0.5 * mass_of(1)), 0.851, 0.0005);
  head_on_pair(1.0, 1.0);
  head_on_pair(0.9, 0.9);
}

TEST(Collision, HeadOnUnequalGrains) { head_on_pair(0.9, 1.1); }

// A grain hitting a wall head-on: the effective mass is the grain's own mass.
void head_on_wall(const std::string& w, double d, const std::string& wall_mu) {
  const std::string key = w;
  Simulation sim(make_scene({{"gravity", "0"}, {"dt", "1.0e-6"}, {key.c_str(), wall_mu}}));
  sim.set_outlet_open(true);  // the base beside the aperture is a plane either way
  const double R = 0.5 * d, gap = 5e-4;
  Vec3 x, v;
  int axis;
  if (w == "front")
    x = {0, 10, R + gap}, v = {0, 0, -1}, axis = 2;
  else if (w == "base")
    x = {3.5, R + gap, 0.6}, v = {0, -1, 0}, axis = 1;
  else
    x = {5 - R - gap, 10, 0.6}, v = {1, 0, 0}, axis = 0;  // right side wall, x = W/2 = 5
  sim.set_grains(grains({{x, v, Vec3::Zero(), d}}));
  const double sign = v[axis];
  auto vn = [axis, sign](const Simulation& s) { return sign * s.grains_by_id().velocity[0][axis]; };
  const Bounce b = bounce(sim, vn);
  const double m = mass_of(d), tc = tc_of(m), e = en_of(m);
  std::printf(
      "[measured] %s wall (mu %s), d=%.2f: t_c %.6e (analytic %.6e, %+.3f%%), e_n %.6f (analytic %.6f, %+.3f%%)\n",
      key.c_str(), wall_mu.c_str(), d, b.tc, tc, 100 * (b.tc / tc - 1), b.e, e, 100 * (b.e / e - 1));
  EXPECT_NEAR(b.tc, tc, 0.01 * tc);
  EXPECT_NEAR(b.e, e, 0.01 * e);
  // The analytic value differs from the pair's: the test can tell m_e = m from m_e = m/2.
  ASSERT_GT(std::abs(en_of(0.5 * m) - e), 0.03 * e);
}

TEST(Collision, HeadOnFrontWall) {
  head_on_wall("front", 1.0, "0.0");
  head_on_wall("front", 0.9, "0.0");
  head_on_wall("front", 1.1, "0.4");  // the frictional (history-keeping) path of the same wall
}

TEST(Collision, HeadOnBase) {
  head_on_wall("base", 1.0, "0.4");
  head_on_wall("base", 1.1, "0.4");
}

TEST(Collision, HeadOnSideWall) { head_on_wall("right", 1.0, "0.4"); }

// At the paper's dt = 1e-4 a grain pair is resolved in only ~16 steps, and the result depends on
// where within a step the contact begins (the dashpot, largest at entry and exit, acts only at whole
// steps). Averaged over that phase (20 initial gaps spread over one step of approach), the
// restitution agrees with the analytic value to 1 %, and the contact lasts the analytic time to
// within one step; every single phase is within 1 % too (measured: 0.1 %). Only a contact that
// begins exactly on a step (overlap exactly 0 there, a measure-zero case the phases here avoid) is
// off by more: 2.0 % (e_n = 0.868), measured separately.
TEST(Collision, HeadOnAtPaperTimeStep) {
  const double m_e = 0.5 * mass_of(1), tc = tc_of(m_e), e = en_of(m_e), dt = 1e-4;
  const int phases = 20;
  double e_sum = 0, tc_sum = 0, e_worst = 0;
  for (int k = 0; k < phases; ++k) {
    Simulation sim(make_scene({{"gravity", "0"}}));
    const double gap = 1e-3 + 2 * dt * (k + 0.5) / phases;  // the approach speed is 2
    sim.set_grains(grains({{{-0.5 - 0.5 * gap, 10, 0.6}, {1, 0, 0}, Vec3::Zero(), 1.0},
                           {{0.5 + 0.5 * gap, 10, 0.6}, {-1, 0, 0}, Vec3::Zero(), 1.0}}));
    auto vn = [](const Simulation& s) {
      const auto g = s.grains_by_id();
      return g.velocity[0].x() - g.velocity[1].x();
    };
    const Bounce b = bounce(sim, vn);
    e_sum += b.e / phases;
    tc_sum += b.tc / phases;
    e_worst = std::max(e_worst, std::abs(b.e / e - 1));
  }
  std::printf(
      "[measured] pair at dt=1e-4, mean over %d phases: t_c %.4e (analytic %.4e, %+.2f steps), e_n %.5f "
      "(analytic %.5f, %+.3f%%), worst phase %.3f%%\n",
      phases, tc_sum, tc, (tc_sum - tc) / dt, e_sum, e, 100 * (e_sum / e - 1), 100 * e_worst);
  EXPECT_NEAR(e_sum, e, 0.01 * e);
  EXPECT_NEAR(tc_sum, tc, dt);
  EXPECT_LT(e_worst, 0.01);
}

// --- Friction ------------------------------------------------------------------------------------

// A sphere sent sliding on the frictional base: while it slides, friction mu m g decelerates it and
// spins it up, until the contact point stops slipping at t = 2 v0 / (7 mu g); from then on it rolls at
// 5/7 v0 (angular momentum about the contact point is conserved).
TEST(Friction, SlidingSphereStartsRolling) {
  Simulation sim(make_scene({{"width", "40"}}));  // base plane from x = 2 to 20
  const double d = 1, R = 0.5, m = mass_of(d), v0 = 1, g = 1;
  const double y_eq = R - m * g / kn;  // at rest on the base: static overlap m g / k_n
  sim.set_grains(grains({{{4, y_eq, 0.6}, {v0, 0, 0}, Vec3::Zero(), d}}));
  const double dt = sim.scene().integration.dt;
  const double t_roll = 2 * v0 / (7 * mu * g);
  double t_cross = -1, slip_prev = v0, worst_ratio = 0;
  std::vector<double> vx;  // after each step
  const long steps = std::lround(1.5 / dt);
  for (long s = 1; s <= steps; ++s) {
    sim.step(1);
    const auto st = sim.grains_by_id();
    const Vec3 v = st.velocity[0], w = st.omega[0];
    vx.push_back(v.x());
    // Velocity of the contact point: v - R w x n, n = +y.
    const double slip = (v - R * w.cross(Vec3::UnitY())).x();
    if (t_cross < 0 && slip <= 0) t_cross = (s - 1 + slip_prev / (slip_prev - slip)) * dt;  // linear interpolation
    slip_prev = slip;
    const Vec3 f = contact_force_of(sim, 0, g);
    const double ft = std::hypot(f.x(), f.z());
    worst_ratio = std::max(worst_ratio, ft / (mu * std::abs(f.y())));
  }
  auto v_at = [&](double t) { return vx[std::lround(t / dt) - 1]; };
  const double decel = (v_at(0.1) - v_at(0.6)) / 0.5;
  const auto st = sim.grains_by_id();
  std::printf(
      "[measured] sliding: deceleration %.6f (mu g = %.6f), rolling from t = %.6f (2 v0/(7 mu g) = %.6f), "
      "final v %.6f (5/7 v0 = %.6f), final omega_z R / v %.6f, max |F_t| / (mu |F_n|) = %.12f\n",
      decel, mu * g, t_cross, t_roll, st.velocity[0].x(), 5.0 / 7 * v0, st.omega[0].z() * R / st.velocity[0].x(),
      worst_ratio);
  EXPECT_NEAR(decel, mu * g, 0.01 * mu * g);
  EXPECT_NEAR(t_cross, t_roll, 0.01 * t_roll);
  EXPECT_NEAR(st.velocity[0].x(), 5.0 / 7 * v0, 0.01 * 5.0 / 7 * v0);
  // Rolling without slipping: omega_z = -v / R; and it keeps rolling at constant speed.
  EXPECT_NEAR(st.omega[0].z() * R, -st.velocity[0].x(), 1e-3);
  EXPECT_NEAR(v_at(1.0), v_at(1.5), 1e-4);
  // Coulomb: |F_t| <= mu |F_n| at every step (round-off allowed).
  EXPECT_LE(worst_ratio, 1 + 1e-9);
  // No motion across the thickness, no lift-off.
  EXPECT_LT(std::abs(st.position[0].z() - 0.6), 1e-12);
  EXPECT_NEAR(st.position[0].y(), y_eq, 1e-6);
}

// The contact law itself: over many random contacts, the tangential force never exceeds mu |F_n|;
// it lies in the tangent plane; n x F_t is reported consistently; the kept history lies in the tangent
// plane; below the cap the force is exactly Eq. (2).
TEST(Friction, CoulombCapOnRandomContacts) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1, 1), pos(0, 1);
  auto unit = [&]() {
    Vec3 v;
    do v = Vec3(u(rng), u(rng), u(rng));
    while (v.norm() < 0.1 || v.norm() > 1);
    return Vec3(v.normalized());
  };
  long capped = 0, elastic = 0, tensile = 0;
  double worst = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const double mu_t = trial % 10 == 0 ? 0.0 : 1.0 * pos(rng);
    const SpringDashpot law{kn, gn, kt, gt, mu_t};
    const Vec3 n = unit();
    const double delta = 0.05 * pos(rng) * pos(rng);
    const double scale = std::pow(10.0, 3 * u(rng));  // relative velocities from 1e-3 to 1e3
    const Vec3 v_rel = scale * Vec3(u(rng), u(rng), u(rng));
    const double m_e = 0.1 + pos(rng);
    // Any old history, including one not in the current tangent plane (the contact rotated).
    Vec3 shear = (trial % 3 == 0) ? Vec3::Zero() : Vec3(1e-3 * pos(rng) * Vec3(u(rng), u(rng), u(rng)));
    const double dt = 1e-4;
    const Vec3 shear_rotated = shear - shear.dot(n) * n;
    const Vec3 shear0 = shear;
    const ContactForce f = contact_force<true>(law, delta, n, v_rel, m_e, 0.5, shear, dt);
    const double fn = f.force.dot(n);
    const Vec3 ft = f.force - fn * n;
    const double ft_norm = f.n_cross_ft.norm();  // |n x F_t| = |F_t|: no round-off from the projection
    const double v_n = v_rel.dot(n);
    ASSERT_NEAR(fn, kn * delta - m_e * gn * v_n, 1e-12 * (kn * delta + m_e * gn * std::abs(v_n)));
    if (fn < 0) ++tensile;
    if (mu_t > 0) worst = std::max(worst, ft_norm / (mu_t * std::abs(fn)));
    ASSERT_LE(ft_norm, mu_t * std::abs(fn) * (1 + 1e-12)) << "trial " << trial;
    // The force is F_n n + F_t with F_t in the tangent plane, and n x F_t is reported consistently.
    ASSERT_LT((ft - (-n.cross(f.n_cross_ft))).norm(), 1e-12 * f.force.norm());
    ASSERT_LT(std::abs(shear.dot(n)), 1e-12 * (1 + shear.norm()));
    // Below the cap: exactly Eq. (2) with the history carried into the tangent plane (length kept).
    const Vec3 v_t = v_rel - v_n * n;
    Vec3 carried = shear_rotated;
    if (carried.norm() > 0) carried *= shear0.norm() / carried.norm();
    const Vec3 trial_ft = -kt * (carried + v_t * dt) - m_e * gt * v_t;
    if (trial_ft.norm() < mu_t * std::abs(fn) * (1 - 1e-9)) {
      ++elastic;
      ASSERT_LT((ft - trial_ft).norm(), 1e-9 * (1 + trial_ft.norm()));
      ASSERT_LT((shear - (carried + v_t * dt)).norm(), 1e-12);
    } else {
      ++capped;
      ASSERT_NEAR(ft.norm(), mu_t * std::abs(fn), 1e-9 * (1 + mu_t * std::abs(fn)));
      // The capped force is the trial force rescaled (same direction).
      const Vec3 ft_exact = -n.cross(f.n_cross_ft);  // F_t without the round-off of the projection
      if (ft_exact.norm() > 1e-9 * trial_ft.norm()) {
        ASSERT_GT(ft_exact.normalized().dot(trial_ft.normalized()), 1 - 1e-9);
      }
    }
  }
  std::printf("[measured] random contacts: %ld capped, %ld elastic, %ld tensile; max |F_t|/(mu|F_n|) = %.15f\n", capped,
              elastic, tensile, worst);
  // Both branches, and tensile normal forces (end of a damped contact), were exercised.
  EXPECT_GT(capped, 10000);
  EXPECT_GT(elastic, 10000);
  EXPECT_GT(tensile, 1000);
  // Without friction the force is purely normal.
  Vec3 shear = Vec3(1, 2, 3) * 1e-3;
  const SpringDashpot law{kn, gn, kt, gt, mu};
  const ContactForce f = contact_force<false>(law, 0.01, Vec3::UnitY(), Vec3(3, -1, 2), 0.5, 0.5, shear, 1e-4);
  EXPECT_EQ(f.force.x(), 0.0);
  EXPECT_EQ(f.force.z(), 0.0);
  EXPECT_EQ(f.n_cross_ft, Vec3::Zero());
}

// Eqs. (1) and (2) for a grain-grain contact written plainly, with branches and Eigen, as the paper
// states them: the reference that the solver's branch-free law (run on vector lanes in the pair
// pass) must reproduce to the last bit, for open, sticking and sliding contacts alike.
bool reference_grain_grain(const SpringDashpot& p, const Vec3& r, double Ri, double Rj, const Vec3& vi, const Vec3& wi,
                           const Vec3& vj, const Vec3& wj, double m_e, Vec3& shear, double dt, Vec3& force, Vec3& nxft) {
  const double r2 = r.squaredNorm(), reach = Ri + Rj;
  if (r2 >= reach * reach) {
    shear.setZero();
    force.setZero();
    nxft.setZero();
    return false;
  }
  const double inv_r = 1.0 / std::sqrt(r2);
  const Vec3 n = r * inv_r;
  const double delta = reach - r2 * inv_r;
  const Vec3 v_rel = vi - vj - (Ri * wi + Rj * wj).cross(n);
  const double v_n = v_rel.dot(n);
  const double f_n = p.k_n * delta - m_e * p.gamma_n * v_n;
  const Vec3 v_t = v_rel - v_n * n;
  const double len0_2 = shear.squaredNorm();
  shear -= shear.dot(n) * n;
  const double len1_2 = shear.squaredNorm();
  if (len1_2 > 0) shear *= std::sqrt(len0_2 / len1_2);
  shear += v_t * dt;
  Vec3 f_t = -p.k_t * shear - m_e * p.gamma_t * v_t;
  const double cap = p.mu * std::abs(f_n);
  const double ft2 = f_t.squaredNorm();
  if (ft2 > cap * cap) {
    f_t *= cap / std::sqrt(ft2);
    shear = -(f_t + m_e * p.gamma_t * v_t) / p.k_t;
  }
  force = f_n * n + f_t;
  nxft = n.cross(f_t);
  return true;
}

TEST(Friction, BranchFreeLawIsBitwiseTheReference) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1, 1), pos(0, 1);
  const SpringDashpot law{kn, gn, kt, gt, mu};
  long open = 0, sliding = 0, sticking = 0, fresh = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const double Ri = 0.45 + 0.1 * pos(rng), Rj = 0.45 + 0.1 * pos(rng);
    // separations from 4 % overlap to 2 % gap; a tenth of the contacts start without history
    const Vec3 r = (Ri + Rj) * (0.96 + 0.06 * pos(rng)) * Vec3(u(rng), u(rng), u(rng)).normalized();
    const Vec3 vi(3 * u(rng), 3 * u(rng), 3 * u(rng)), vj(3 * u(rng), 3 * u(rng), 3 * u(rng));
    const Vec3 wi(10 * u(rng), 10 * u(rng), 10 * u(rng)), wj(10 * u(rng), 10 * u(rng), 10 * u(rng));
    // history lengths from 1e-5 to 0.1 d: from deep sticking to gross sliding
    const double len = std::pow(10.0, -5 + 4 * pos(rng));
    const Vec3 s0 = trial % 10 == 0 ? Vec3::Zero() : Vec3(len * Vec3(u(rng), u(rng), u(rng)));
    const double m_e = 1.0 / (1.0 / (M_PI / 6 * 8 * Ri * Ri * Ri) + 1.0 / (M_PI / 6 * 8 * Rj * Rj * Rj));
    Vec3 s_ref = s0, f_ref, t_ref;
    const bool touch_ref = reference_grain_grain(law, r, Ri, Rj, vi, wi, vj, wj, m_e, s_ref, 1e-4, f_ref, t_ref);
    Vec3 s = s0;
    ContactForce f;
    double overlap;
    const bool touch = grain_grain<true>(law, r, Ri, Rj, vi, wi, vj, wj, m_e, s, 1e-4, f, overlap);
    ASSERT_EQ(touch, touch_ref) << "trial " << trial;
    for (int c = 0; c < 3; ++c) {
      // bitwise: == on doubles, and the sign of a zero too
      ASSERT_EQ(f.force[c], f_ref[c]) << "trial " << trial;
      ASSERT_EQ(f.n_cross_ft[c], t_ref[c]) << "trial " << trial;
      ASSERT_EQ(s[c], s_ref[c]) << "trial " << trial;
      ASSERT_EQ(std::signbit(s[c]), std::signbit(s_ref[c])) << "trial " << trial;
    }
    if (!touch) ++open;
    else if (s0 == Vec3::Zero()) ++fresh;
    else if (f.n_cross_ft.norm() >= mu * std::abs(f.force.dot(r.normalized())) * (1 - 1e-12)) ++sliding;
    else ++sticking;
  }
  std::printf("[measured] branch-free law = reference, bitwise: %ld open, %ld sticking, %ld sliding, %ld without history\n",
              open, sticking, sliding, fresh);
  EXPECT_GT(open, 10000);
  EXPECT_GT(sticking, 10000);
  EXPECT_GT(sliding, 10000);
  EXPECT_GT(fresh, 5000);
}

// A grain against a surface as forces.cpp joins them: the surface's record, then the law's join.
template <class Shape, class... Open>
bool touch(const SpringDashpot& law, const Shape& s, const Vec3& x, double R, const Vec3& v, const Vec3& w, double m,
           Vec3& shear, double dt, ContactForce& out, double& overlap, Open... open) {
  SurfaceContact c;
  if (!s.contact(x, R, open..., c)) return false;
  const law::Contact k = law::join<true>(law, true, surface_record<true>(c, R, v, w, m), law::v3(shear), dt);
  shear = law::eigen(k.shear);
  out = {law::eigen(k.f.force), law::eigen(k.f.n_cross_ft)};
  overlap = k.overlap;
  return true;
}

// The same bound for the geometric wrappers (grain-grain, plane, edge), the forms the solver calls.
TEST(Friction, CoulombCapOnGrainPlaneEdge) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1, 1), pos(0, 1);
  const SpringDashpot law{kn, gn, kt, gt, mu};
  long touching = 0;
  for (int trial = 0; trial < 50000; ++trial) {
    const double R = 0.45 + 0.1 * pos(rng);
    const Vec3 v(5 * u(rng), 5 * u(rng), 5 * u(rng)), w(20 * u(rng), 20 * u(rng), 20 * u(rng));
    Vec3 shear = 1e-4 * Vec3(u(rng), u(rng), u(rng));
    ContactForce f;
    double overlap = 0;
    Vec3 n;
    bool t = false;
    switch (trial % 3) {
      case 0: {
        const Vec3 r = (2 * R - 0.04 * pos(rng)) * Vec3(u(rng), u(rng), u(rng)).normalized();
        t = grain_grain<true>(law, r, R, R, v, w, -v, w, 0.3, shear, 1e-4, f, overlap);
        n = r.normalized();
        break;
      }
      case 1: {
        const Vec3 x(u(rng), R - 0.04 * pos(rng), u(rng));
        t = touch(law, Plane{Vec3::Zero(), Vec3::UnitY()}, x, R, v, w, 0.5, shear, 1e-4, f, overlap, false);
        n = Vec3::UnitY();
        break;
      }
      default: {
        const double a = M_PI * pos(rng);
        const Vec3 x = Vec3(2, 0, 0.6) + (R - 0.04 * pos(rng)) * Vec3(std::cos(a), std::sin(a), 0);
        t = touch(law, Line{Vec3(2, 0, 0), Vec3::UnitZ()}, x, R, v, w, 0.5, shear, 1e-4, f, overlap);
        n = Vec3(x.x() - 2, x.y(), 0).normalized();
        break;
      }
    }
    if (!t) continue;
    ++touching;
    const double fn = f.force.dot(n);
    ASSERT_GT(overlap, 0);
    ASSERT_LT(std::abs(f.n_cross_ft.dot(n)), 1e-9 * (1 + f.n_cross_ft.norm()));
    ASSERT_LE(f.n_cross_ft.norm(), mu * std::abs(fn) * (1 + 1e-12)) << "trial " << trial;
    ASSERT_LE((f.force - fn * n).norm(), mu * std::abs(fn) * (1 + 1e-9) + 1e-12 * f.force.norm());
  }
  EXPECT_GT(touching, 40000);
}

// A frictionless (front) wall: a grain sliding and spinning while it bounces off it keeps its
// tangential velocity and its spin; a frictional front wall changes both (the test can fail).
TEST(Friction, FrictionlessFrontWallNoTangentialForce) {
  auto run = [](const std::string& front_mu) {
    Simulation sim(make_scene({{"gravity", "0"}, {"dt", "1.0e-6"}, {"front", front_mu}}));
    sim.set_grains(grains({{{0, 10, 0.5005}, {0.7, -0.3, -1}, {2, -3, 5}, 1.0}}));
    Vec3 worst_ft = Vec3::Zero();
    for (int s = 0; s < 4000; ++s) {
      sim.step(1);
      const Vec3 f = sim.grains_by_id().force[0];  // gravity 0: all of it is the wall's
      if (std::hypot(f.x(), f.y()) > std::hypot(worst_ft.x(), worst_ft.y())) worst_ft = f;
    }
    EXPECT_EQ(sim.contact_count(), 0) << "the bounce is over";
    return std::make_pair(sim.grains_by_id(), worst_ft);
  };
  const auto [smooth, ft_smooth] = run("0.0");
  const Vec3 v = smooth.velocity[0], w = smooth.omega[0];
  std::printf(
      "[measured] frictionless front wall: v after (%.17g, %.17g, %.17g), omega after (%.17g, %.17g, %.17g), "
      "largest tangential force %.3g\n",
      v.x(), v.y(), v.z(), w.x(), w.y(), w.z(), std::hypot(ft_smooth.x(), ft_smooth.y()));
  EXPECT_NEAR(v.x(), 0.7, 1e-12);
  EXPECT_NEAR(v.y(), -0.3, 1e-12);
  EXPECT_GT(v.z(), 0.5);  // it did bounce
  EXPECT_LT((w - Vec3(2, -3, 5)).norm(), 1e-12);
  EXPECT_LT(std::hypot(ft_smooth.x(), ft_smooth.y()), 1e-12);
  const auto [rough, ft_rough] = run("0.4");
  std::printf("[measured] frictional front wall (control): v after (%.6f, %.6f, %.6f), |omega change| %.4f\n",
              rough.velocity[0].x(), rough.velocity[0].y(), rough.velocity[0].z(),
              (rough.omega[0] - Vec3(2, -3, 5)).norm());
  EXPECT_GT(std::abs(rough.velocity[0].x() - 0.7), 1e-2);
  EXPECT_GT((rough.omega[0] - Vec3(2, -3, 5)).norm(), 0.1);
}

// A sustained contact with frictionless front and rear walls: a grain a hair thicker than the silo,
// held between both, slides and spins for 2 time units without losing either.
TEST(Friction, FrictionlessWallsSustainedContact) {
  Simulation sim(make_scene({{"gravity", "0"}}));
  ASSERT_TRUE(sim.effects().rotation);  // rotation is integrated (grain and base friction exist)
  const Vec3 v0(0.8, 0.25, 0), w0(1.5, -2, 4);
  sim.set_grains(grains({{{-2, 10, 0.6}, v0, w0, 1.2004}}));  // overlaps each wall by 2e-4
  for (int chunk = 0; chunk < 20; ++chunk) {
    sim.step(1000);
    ASSERT_EQ(sim.contact_count(), 2);
  }
  const auto s = sim.grains_by_id();
  std::printf("[measured] held between frictionless walls for 2 time units: |dv| %.3g, |domega| %.3g, |z - t/2| %.3g\n",
              (s.velocity[0] - Vec3(v0.x(), v0.y(), s.velocity[0].z())).norm(), (s.omega[0] - w0).norm(),
              std::abs(s.position[0].z() - 0.6));
  EXPECT_NEAR(s.velocity[0].x(), v0.x(), 1e-12);
  EXPECT_NEAR(s.velocity[0].y(), v0.y(), 1e-12);
  EXPECT_LT((s.omega[0] - w0).norm(), 1e-12);
  EXPECT_NEAR(s.position[0].x(), -2 + 2 * v0.x(), 1e-9);
}

// --- Oblique impact on the base ------------------------------------------------------------------

struct Oblique {
  double dvt, dwz, L_before, L_after;
};

Oblique oblique_impact(double tan_theta, double* worst_ratio = nullptr) {
  Simulation sim(make_scene({{"gravity", "0"}, {"dt", "1.0e-6"}}));
  const double R = 0.5, vn = 1;
  sim.set_grains(grains({{{3.0, R + 2e-4, 0.6}, {tan_theta * vn, -vn, 0}, Vec3::Zero(), 1.0}}));
  const double m = mass_of(1), I = 0.4 * m * R * R;
  double ratio = 0;
  bool started = false;
  for (int s = 0; s < 20000; ++s) {
    sim.step(1);
    if (sim.contact_count() > 0) {
      started = true;
      const Vec3 f = sim.grains_by_id().force[0];
      if (std::abs(f.y()) > 0) ratio = std::max(ratio, std::hypot(f.x(), f.z()) / (mu * std::abs(f.y())));
    } else if (started) {
      break;
    }
  }
  EXPECT_TRUE(started);
  EXPECT_EQ(sim.contact_count(), 0);
  if (worst_ratio) *worst_ratio = ratio;
  const auto st = sim.grains_by_id();
  // Angular momentum about the contact point (below the centre): L_z = I w_z - m R v_x.
  return {st.velocity[0].x() - tan_theta * vn, st.omega[0].z(), -m * R * tan_theta * vn,
          I * st.omega[0].z() - m * R * st.velocity[0].x()};
}

// Rigid-body theory with Coulomb friction: an impact at tan(theta) = v_t / v_n slides throughout when
// tan(theta) > (7/2) mu (1 + e), and then the tangential velocity changes by mu (1 + e) v_n.
// In the spring-dashpot model the contact ends with a short tensile phase (the dashpot pulls while
// the overlap closes), during which the cap mu |F_n| still acts: the tangential impulse is
// mu * integral |F_n| dt = mu m (v_n (1 - e) + 2 |u'(t0)|), u'(t0) the overlap rate where F_n = 0.
// That exceeds the rigid-body value by ~0.9 % for these parameters; we compare with both.
// Just above the threshold the model sticks a little early (its tangential dashpot lowers the trial
// force while the slip decelerates): at 1.15x the threshold the impulse is 0.3 % below the model's
// sliding value, so the tight comparison starts at 1.5x; 1.15x is held to the rigid-body 1.2 %.
TEST(ObliqueImpact, GrossSlidingAboveThreshold) {
  const double m = mass_of(1), e = en_of(m), vn = 1;
  const double beta = 0.5 * gn, w = std::sqrt(kn / m - beta * beta);
  const double wt0 = M_PI - std::atan(2 * beta * w / (w * w - beta * beta));
  const double u0 = vn * std::exp(-beta * wt0 / w) * (std::cos(wt0) - beta / w * std::sin(wt0));  // < 0
  const double dvt_model = mu * (vn * (1 - e) + 2 * std::abs(u0));
  const double dvt_rigid = mu * (1 + e) * vn;
  const double threshold = 3.5 * mu * (1 + e);
  std::printf("[expected] tan(theta) threshold %.4f, rigid-body dv_t %.6f, spring-dashpot dv_t %.6f (%+.3f%%)\n",
              threshold, dvt_rigid, dvt_model, 100 * (dvt_model / dvt_rigid - 1));
  for (double tt : {1.5 * threshold, 2.0 * threshold, 4.0 * threshold}) {
    double ratio;
    const Oblique o = oblique_impact(tt, &ratio);
    std::printf(
        "[measured] tan(theta) = %.3f: dv_t %.6f (rigid %+.3f%%, model %+.3f%%), L about contact %.12f -> %.12f, "
        "max |F_t|/(mu|F_n|) %.12f\n",
        tt, -o.dvt, 100 * (-o.dvt / dvt_rigid - 1), 100 * (-o.dvt / dvt_model - 1), o.L_before, o.L_after, ratio);
    // Against the model's exact impulse: 0.2 % (dt = 1e-6 resolves the contact in 2300 steps).
    EXPECT_NEAR(-o.dvt, dvt_model, 0.002 * dvt_model);
    // Against the rigid-body formula: the tensile tail (0.94 %) plus the same 0.2 %.
    EXPECT_NEAR(-o.dvt, dvt_rigid, 0.012 * dvt_rigid);
    // Friction's torque acts about the contact point: angular momentum about it is conserved.
    EXPECT_NEAR(o.L_after, o.L_before, 1e-9 * std::abs(o.L_before));
    EXPECT_LE(ratio, 1 + 1e-9);
  }
}

TEST(ObliqueImpact, JustAboveThreshold) {
  const double m = mass_of(1), e = en_of(m);
  const double threshold = 3.5 * mu * (1 + e), dvt_rigid = mu * (1 + e);
  const Oblique o = oblique_impact(1.15 * threshold);
  std::printf("[measured] tan(theta) = %.3f: dv_t %.6f (rigid %.6f, %+.3f%%)\n", 1.15 * threshold, -o.dvt, dvt_rigid,
              100 * (-o.dvt / dvt_rigid - 1));
  EXPECT_NEAR(-o.dvt, dvt_rigid, 0.012 * dvt_rigid);
}

// Below the threshold the contact point stops slipping during the impact: less tangential impulse
// than sliding throughout would give (at least 1 % less), but at least the rigid-body sticking result
// (2/7) v_t (the tangential spring of the model can only add a tangential rebound to it).
TEST(ObliqueImpact, NoGrossSlidingBelowThreshold) {
  const double m = mass_of(1), e = en_of(m);
  const double threshold = 3.5 * mu * (1 + e), dvt_sliding = mu * (1 + e) * 1.009;  // model value, see above
  for (double tt : {0.3 * threshold, 0.7 * threshold}) {
    const Oblique o = oblique_impact(tt);
    std::printf(
        "[measured] tan(theta) = %.3f (below threshold): dv_t %.6f; sliding value %.6f, sticking (2/7) v_t %.6f\n", tt,
        -o.dvt, dvt_sliding, 2.0 / 7 * tt);
    EXPECT_LT(-o.dvt, 0.99 * dvt_sliding);
    EXPECT_GE(-o.dvt, 2.0 / 7 * tt);
    EXPECT_NEAR(o.L_after, o.L_before, 1e-9 * std::abs(o.L_before));
  }
}

// --- Rest and free fall --------------------------------------------------------------------------

TEST(Motion, GrainAtRestOnBaseStaysAtRest) {
  Simulation sim(make_scene({}));
  const double d = 1.0, R = 0.5, m = mass_of(d);
  const double y_eq = R - m / kn;
  // One grain exactly at its equilibrium, one dropped from a hair above (it settles, then rests).
  sim.set_grains(grains(
      {{{3, y_eq, 0.6}, Vec3::Zero(), Vec3::Zero(), d}, {{-3.5, 0.55 + 1e-4, 0.6}, Vec3::Zero(), Vec3::Zero(), 1.1}}));
  sim.step(20000);  // 2 time units: the dropped one has settled (damping time 2 / gamma_n = 0.01)
  const auto a = sim.grains_by_id();
  sim.step(100000);  // 10 time units = 1e5 steps at rest
  const auto b = sim.grains_by_id();
  for (int i = 0; i < 2; ++i) {
    const double drift = (b.position[i] - a.position[i]).norm();
    const double speed = b.velocity[i].norm();
    std::printf("[measured] grain %d at rest: drift over 1e5 steps %.3g, speed %.3g, spin %.3g, y - y_eq %.3g\n", i,
                drift, speed, b.omega[i].norm(),
                b.position[i].y() - (0.5 * b.diameter[i] - mass_of(b.diameter[i]) / kn));
    EXPECT_LT(drift, 1e-12);
    EXPECT_LT(speed, 1e-12);
    EXPECT_LT(b.omega[i].norm(), 1e-12);
    EXPECT_NEAR(b.position[i].y(), 0.5 * b.diameter[i] - mass_of(b.diameter[i]) / kn, 1e-12);
  }
  EXPECT_EQ(b.position[0].x(), 3.0);
  EXPECT_EQ(b.position[0].z(), 0.6);
  EXPECT_EQ(sim.contact_count(), 2);
}

// A snapshot's contacts (Simulation::contact_snapshot, written into full snapshots): a column of two
// grains at rest on the base, whose pair's normal force carries the upper grain's weight m g; each
// grain's count is what it touches; a grain pressed into the front wall counts the wall too.
TEST(Motion, RestingColumnContactsAndNormalForce) {
  Simulation sim(make_scene({}));
  const double d = 1.0, R = 0.5, m = mass_of(d), g = sim.scene().gravity;
  const double y0 = R - 2 * m * g / kn, y1 = y0 + d - m * g / kn;  // the column's equilibrium (Eq. 1 springs)
  sim.set_grains(grains({{{3, y0, 0.6}, Vec3::Zero(), Vec3::Zero(), d}, {{3, y1, 0.6}, Vec3::Zero(), Vec3::Zero(), d}}));
  sim.step(20000);  // 2 time units: any start-up transient damped (2 / gamma_n = 0.01)
  // The contacts read the pair forces, which a step keeps only when asked (its cross pairs' alone else).
  EXPECT_THROW(sim.contact_snapshot(), RunError);
  sim.keep_pair_forces(true);
  sim.step(1);
  const Simulation::ContactSnapshot c = sim.contact_snapshot();
  const auto s = sim.grains_by_id();
  std::printf("[measured] column: counts %d %d, pair normal force %.12g (m g = %.12g), net force on the top %.3g\n",
              c.count[0], c.count[1], c.normal_force.at(0), m * g, s.force[1].norm());
  EXPECT_EQ(c.count, (std::vector<int32_t>{2, 1}));  // base + upper; lower
  EXPECT_EQ(c.pairs, (std::vector<int64_t>{0, 1}));
  ASSERT_EQ(c.normal_force.size(), 1u);
  EXPECT_NEAR(c.normal_force[0], m * g, 1e-9 * m * g);
  for (int i = 0; i < 2; ++i) EXPECT_LT(s.force[i].norm(), 1e-9 * m * g) << "grain " << i << " is not at rest";
  // Every contact is once in the solver's tally, a grain-grain one twice over the counts.
  auto tally = [](const Simulation::ContactSnapshot& x) {
    return std::accumulate(x.count.begin(), x.count.end(), 0L) - (long)x.normal_force.size();
  };
  EXPECT_EQ(tally(c), sim.contact_count());

  Simulation wall(make_scene({{"gravity", "0"}}));
  wall.set_grains(grains({{{-4, R - 1e-4, R - 1e-4}, Vec3::Zero(), Vec3::Zero(), d}}));  // into the base and the front wall
  wall.keep_pair_forces(true);
  wall.step(1);
  const Simulation::ContactSnapshot w = wall.contact_snapshot();
  EXPECT_EQ(w.count, (std::vector<int32_t>{2}));
  EXPECT_TRUE(w.pairs.empty());
  EXPECT_EQ(tally(w), wall.contact_count());
}

// Velocity Verlet integrates a constant force exactly: y = y0 + v0 t - g t^2 / 2 to round-off.
TEST(Motion, FreeFallIsExact) {
  for (double g : {1.0, 2.5}) {
    Simulation sim(make_scene({{"gravity", std::to_string(g)}}));
    const double y0 = 25, v0 = 0.75;
    sim.set_grains(grains({{{1.3, y0, 0.6}, {0.2, v0, 0}, {0, 0, 3}, 1.0}}));
    const long n = 30000;
    sim.step(n);
    const double t = n * sim.scene().integration.dt;
    const auto s = sim.grains_by_id();
    const double y = y0 + v0 * t - 0.5 * g * t * t;
    std::printf("[measured] free fall g=%.1f, t=%.1f: y %.15f (exact %.15f), v_y %.15f (exact %.15f)\n", g, t,
                s.position[0].y(), y, s.velocity[0].y(), v0 - g * t);
    ASSERT_GT(y, 1);  // still above the base
    EXPECT_NEAR(s.position[0].y(), y, 1e-9);
    EXPECT_NEAR(s.velocity[0].y(), v0 - g * t, 1e-11);
    EXPECT_NEAR(s.position[0].x(), 1.3 + 0.2 * t, 1e-11);
    EXPECT_EQ(s.velocity[0].x(), 0.2);
    EXPECT_EQ(s.omega[0], Vec3(0, 0, 3));
  }
}

// --- Recirculation and the outflow counter -------------------------------------------------------

// A grain falling through the open aperture crosses exit_y and re-enters at the top of the periodic
// box (y + top_y - exit_y) with the velocity it had.
TEST(Recirculation, CrossesSeamWithItsVelocity) {
  Simulation sim(make_scene({}));  // exit_y = -7, top_y = 30
  sim.set_outlet_open(true);
  sim.set_grains(grains({{{0.3, 1.0, 0.6}, {0.1, -2, 0}, Vec3::Zero(), 1.0}}));
  const double dt = sim.scene().integration.dt, L = 30 - (-7);
  auto prev = sim.grains_by_id();
  bool crossed = false;
  for (int s = 0; s < 40000 && !crossed; ++s) {
    sim.step(1);
    const auto now = sim.grains_by_id();
    EXPECT_EQ(sim.contact_count(), 0) << "the grain falls clear of the aperture's edges";
    if (now.position[0].y() > prev.position[0].y()) {
      crossed = true;
      // One velocity-Verlet step of free fall, then the shift by the box height.
      const double v_half = prev.velocity[0].y() - 0.5 * dt;
      const double expected_y = prev.position[0].y() + dt * v_half + L;
      std::printf("[measured] seam crossing: y %.6f -> %.12f (expected %.12f), v_y %.12f -> %.12f\n",
                  prev.position[0].y(), now.position[0].y(), expected_y, prev.velocity[0].y(), now.velocity[0].y());
      EXPECT_LT(prev.position[0].y() + dt * v_half, -7.0);
      EXPECT_NEAR(now.position[0].y(), expected_y, 1e-9);
      EXPECT_GT(now.position[0].y(), 29.0);
      EXPECT_LT(now.position[0].y(), 30.0);
      EXPECT_NEAR(now.velocity[0].y(), prev.velocity[0].y() - dt, 1e-12);
      EXPECT_EQ(now.velocity[0].x(), prev.velocity[0].x());
      EXPECT_EQ(now.position[0].z(), prev.position[0].z());
    }
    prev = now;
  }
  EXPECT_TRUE(crossed);
  EXPECT_EQ(sim.outflow_count(), 1);
}

// Contacts across the seam are computed like any other: a grain just below the top of the box and
// one just above exit_y, one diameter apart through the seam, collide head-on.
TEST(Recirculation, ContactAcrossTheSeam) {
  Simulation sim(make_scene({{"gravity", "0"}, {"dt", "1.0e-6"}}));
  sim.set_outlet_open(true);
  sim.set_grains(grains({{{0.0, -7 + 0.5005, 0.6}, {0, -1, 0}, Vec3::Zero(), 1.0},
                         {{0.0, 30 - 0.5005, 0.6}, {0, 1, 0}, Vec3::Zero(), 1.0}}));
  auto vn = [](const Simulation& s) {
    const auto g = s.grains_by_id();
    return g.velocity[1].y() - g.velocity[0].y();
  };
  const Bounce b = bounce(sim, vn);
  const double m_e = 0.5 * mass_of(1);
  std::printf("[measured] collision across the seam: t_c %.6e (analytic %.6e), e_n %.6f (analytic %.6f)\n", b.tc,
              tc_of(m_e), b.e, en_of(m_e));
  EXPECT_NEAR(b.tc, tc_of(m_e), 0.01 * tc_of(m_e));
  EXPECT_NEAR(b.e, en_of(m_e), 0.01 * en_of(m_e));
}

// The flow-rate counter: grains falling through the open aperture are counted once per crossing of
// the outlet plane, and their mass rho pi d^3 / 6 is summed (in fixed point: half a quantum each).
TEST(Recirculation, OutflowCounterMatchesCrossings) {
  Simulation sim(make_scene({}));
  sim.set_outlet_open(true);
  const std::vector<double> d = {0.9, 0.95, 1.0, 1.05, 1.1};
  const std::vector<double> x = {-1.2, 0.5, -0.4, 1.3, 0.0}, y = {1.0, 2.6, 4.2, 5.8, 7.4};
  std::vector<GrainInit> init;
  double mass = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    init.push_back({{x[i], y[i], 0.6}, Vec3::Zero(), Vec3::Zero(), d[i]});
    mass += mass_of(d[i]);
  }
  sim.set_grains(grains(init));
  // Count the crossings of y = 0 by watching the grains.
  auto below = [](const Simulation& s) {
    std::vector<bool> b;
    for (auto& p : s.grains_by_id().position) b.push_back(p.y() < 0);
    return b;
  };
  std::vector<bool> was = below(sim);
  long crossings = 0, contacts = 0;
  const double tol = 0.5 * Simulation::mass_quantum * d.size();
  for (int pass = 1; pass <= 2; ++pass) {
    // Until every grain has crossed once more (a second time after recirculating from the top).
    while (crossings < pass * (long)d.size()) {
      sim.step(1);
      contacts += sim.contact_count();
      const auto now = below(sim);
      const auto pos = sim.grains_by_id().position;
      for (size_t i = 0; i < d.size(); ++i) {
        if (!was[i] && now[i] && pos[i].y() > -1) ++crossings;  // crossed the outlet plane (not the seam)
      }
      was = now;
      ASSERT_LT(sim.step_count(), 200000);
    }
    std::printf("[measured] after %ld crossings: outflow_count %lld, outflow_mass %.15f (sum of masses %.15f)\n",
                crossings, (long long)sim.outflow_count(), sim.outflow_mass(), pass * mass);
    EXPECT_EQ(sim.outflow_count(), crossings);
    EXPECT_NEAR(sim.outflow_mass(), pass * mass, pass * tol);
  }
  EXPECT_EQ(contacts, 0) << "the grains fell freely through the aperture";
  // A grain thrown back up through the outlet counts negatively (the counter is net).
  Simulation up(make_scene({}));
  up.set_outlet_open(true);
  up.set_grains(grains({{{0, -1, 0.6}, {0, 3, 0}, Vec3::Zero(), 1.0}}));
  up.step(5000);
  EXPECT_EQ(up.outflow_count(), -1);
  EXPECT_NEAR(up.outflow_mass(), -mass_of(1), Simulation::mass_quantum);
}

// --- The aperture's edges are contact surfaces ---------------------------------------------------

// Minimum distance (in the x-y plane) between the grain's centre and the right edge (x = D/2, y = 0).
double edge_distance(const Vec3& x, double half_aperture) { return std::hypot(x.x() - half_aperture, x.y()); }

// A grain in the aperture, its centre a little above the outlet plane, moving horizontally into the
// edge: it bounces back off the corner and never passes through it.
TEST(ApertureEdge, HorizontalHitBouncesOffTheCorner) {
  Simulation sim(make_scene({{"gravity", "0"}}));
  sim.set_outlet_open(true);
  const double R = 0.5, a = 2.0, y0 = 0.3;
  sim.set_grains(grains({{{0.0, y0, 0.6}, {2, 0, 0}, Vec3::Zero(), 1.0}}));
  double dmin = 1e9;
  for (int s = 0; s < 15000; ++s) {
    sim.step(1);
    dmin = std::min(dmin, edge_distance(sim.grains_by_id().position[0], a));
  }
  const auto st = sim.grains_by_id();
  const Vec3 n0 = Vec3(-std::sqrt(R * R - y0 * y0), y0, 0) / R;  // normal at first touch
  std::printf(
      "[measured] horizontal hit on the edge: closest approach %.6f (R = %.2f, overlap %.3g), final v (%.4f, %.4f)\n",
      dmin, R, R - dmin, st.velocity[0].x(), st.velocity[0].y());
  EXPECT_GT(dmin, R - 0.05);
  EXPECT_LT(dmin, R);                    // it did touch
  EXPECT_LT(st.velocity[0].x(), 0);      // thrown back into the aperture
  EXPECT_GT(st.velocity[0].dot(n0), 0);  // moving away from the corner
  EXPECT_LT(st.position[0].x(), a);
}

// Distance from a grain's centre to the solid base with the aperture open: the half-lines y = 0,
// |x| >= D/2, whose nearest point is the corner when the centre is above the aperture.
double base_clearance(const Vec3& x, double half_aperture) {
  if (std::abs(x.x()) >= half_aperture) return std::abs(x.y());
  return edge_distance(Vec3(std::abs(x.x()), x.y(), 0), half_aperture);
}

// A grain falling onto an edge, its centre just inside the aperture: it bounces off the corner along
// the corner's normal (restitution e_n of m_e = m in the normal direction, at most mu (1 + e) |v_n|
// of tangential change), is thrown into the aperture and falls through, never through the base.
// One whose centre is just outside lands on the plane and bounces straight up. It arrives at 1
// sqrt(g d); dt = 1e-5 resolves the contact in 230 steps, so the per-impact restitution is known to
// 0.2 % (at dt = 1e-4 it varies by +-2 % with the phase of the first contact), and gravity adds
// g t_c / v = 0.2 % over the contact: 1 % tolerance. The normal turns while the grain slides round
// the corner, so the incoming velocity is projected on the normal at the first contact and the
// outgoing one on the normal at the last.
TEST(ApertureEdge, FallingOntoTheEdge) {
  const double R = 0.5, a = 2.0, e = en_of(mass_of(1));
  for (double offset : {-0.2, -0.45, 0.2}) {
    Simulation sim(make_scene({{"dt", "1.0e-5"}}));
    sim.set_outlet_open(true);
    const double y_touch = offset < 0 ? std::sqrt(R * R - offset * offset) : R;
    sim.set_grains(grains({{{a + offset, y_touch + 1e-3, 0.6}, {0, -1, 0}, Vec3::Zero(), 1.0}}));
    double clearance = 1e9;
    Vec3 v_in = Vec3::Zero(), v_out = Vec3::Zero(), x_in = Vec3::Zero(), x_out = Vec3::Zero();
    int phase = 0;  // 0 falling, 1 in the first contact, 2 after it
    auto before = sim.grains_by_id();
    for (int s = 0; s < 300000; ++s) {
      sim.step(1);
      const auto now = sim.grains_by_id();
      clearance = std::min(clearance, base_clearance(now.position[0], a));
      if (phase == 0 && sim.contact_count() > 0) phase = 1, v_in = before.velocity[0], x_in = now.position[0];
      if (phase == 1 && sim.contact_count() == 0) phase = 2, v_out = now.velocity[0], x_out = before.position[0];
      before = now;
      if (phase == 2 && (offset > 0 || now.position[0].y() < -R - 0.1)) break;
    }
    const auto st = sim.grains_by_id();
    // The contact normal: from the corner (inside) or the plane (outside) to the centre.
    auto normal = [&](const Vec3& x) {
      return offset < 0 ? Vec3(Vec3(x.x() - a, x.y(), 0).normalized()) : Vec3::UnitY();
    };
    const Vec3 n = normal(x_in), n_out = normal(x_out);
    const double vn_in = v_in.dot(n), vn_out = v_out.dot(n_out);
    const double dvt = ((v_out - v_out.dot(n) * n) - (v_in - vn_in * n)).norm();
    std::printf(
        "[measured] falling onto the edge at offset %+.2f: normal (%.3f, %.3f), v_n %.4f -> %.4f (ratio %.5f, e_n "
        "%.5f), "
        "tangential change %.4f (cap %.4f), closest approach to the base %.5f, final (%.3f, %.3f)\n",
        offset, n.x(), n.y(), vn_in, vn_out, -vn_out / vn_in, e, dvt, mu * (1 + e) * std::abs(vn_in), clearance,
        st.position[0].x(), st.position[0].y());
    ASSERT_EQ(phase, 2) << "the grain touched the base and left it";
    EXPECT_NEAR(-vn_out / vn_in, e, 0.01 * e);
    EXPECT_LE(dvt, mu * (1 + e) * std::abs(vn_in) * 1.02);  // Coulomb (plus the tensile tail, < 1 %)
    EXPECT_GT(clearance, R - 0.05);
    if (offset < 0) {
      EXPECT_LT(v_out.x(), -0.2);  // thrown into the aperture
      EXPECT_LT(st.position[0].y(), -R - 0.1) << "fell through the aperture";
      EXPECT_LT(std::abs(st.position[0].x()), a - R);
    } else {
      EXPECT_EQ(v_out.x(), 0.0);  // plane normal: no sideways kick
      EXPECT_GT(v_out.y(), 0.0);
    }
  }
}

}  // namespace

// -- the set-up's mirror symmetry (issue 11; docs/statistics.md, "The symmetry finding") ------------
// The silo is mirror-symmetric about x = 0 by design; the obstacle's bumps (laid from angle 0, with an
// odd count every bump's mirror image fell on a gap) and the fill lattice (rows from the left wall)
// were not. These tests hold the solver's layouts to the symmetry.
namespace {

// The largest distance from a point's mirror image (-x, y, z) to the nearest point of the set.
double mirror_miss(const std::vector<Vec3>& p) {
  double worst = 0;
  for (const auto& a : p) {
    double best = INFINITY;
    for (const auto& b : p) best = std::min(best, (Vec3(-a.x(), a.y(), a.z()) - b).norm());
    worst = std::max(worst, best);
  }
  return worst;
}

std::vector<Vec3> bumps_of(const FixedGrains& f) {
  std::vector<Vec3> p;
  for (size_t i = 0; i < f.size(); ++i) p.push_back(f.pos.get(i));
  return p;
}

TEST(Symmetry, MirrorMissSeesTheOldBumpLayout) {
  // the layout before commit c136505: 101 bumps from angle 0 on the ring r = 4.85 d; the mirror image of
  // the bump at angle a is at pi - a, half way between two bumps: 2 r sin(pi / 202) from the nearest
  const double r = 4.85;
  std::vector<Vec3> old;
  for (int k = 0; k < 101; ++k) old.push_back(Vec3(r * std::cos(2 * M_PI * k / 101), r * std::sin(2 * M_PI * k / 101), 0.6));
  EXPECT_NEAR(mirror_miss(old), 2 * r * std::sin(M_PI / 202), 1e-12);
}

TEST(Symmetry, ObstacleBumpsAreMirrorSymmetricForOddAndEvenCounts) {
  // bumps per ring floor(2 pi r / d_b), r = (d_o - d_b) / 2: 101 for the paper's d_o = 10 (odd), 59 for
  // the CI's d_o = 6 (odd), 60 for 6.1 (even), 17 for 2 (odd), 20 for 2.3 (even), 3 (the floor) for 0.5
  const std::vector<std::pair<double, int>> cases = {{10.0, 101}, {6.0, 59}, {6.1, 60}, {2.0, 17}, {2.3, 20}, {0.5, 3}};
  bool odd = false, even = false;
  for (const auto& [d_o, count] : cases) {
    for (double thickness : {0.3, 1.2}) {
      ObstacleSpec ob;
      ob.diameter = d_o;
      ob.h_o = 5;
      ob.bump_diameter = 0.3;
      ob.reference = HoReference::lowest_point;
      const FixedGrains f = make_obstacle(ob, thickness);
      const size_t layers = thickness > 0.3 ? 4 : 1;  // (1.2 - 0.3) / 0.3 + 1 layers across the thickness
      ASSERT_EQ(f.size(), layers * count) << "d_o = " << d_o << ", thickness " << thickness;
      const auto p = bumps_of(f);
      const double miss = mirror_miss(p);
      std::printf("[measured] d_o = %g, %d bumps per ring, %zu layers: largest mirror miss %.3g d\n", d_o, count,
                  layers, miss);
      EXPECT_LT(miss, 1e-12) << "d_o = " << d_o << ": a bump without a mirror partner";
      // the lowest bump touches y = h_o: the h_o reference (lowest point of the envelope), at x = 0
      double lowest = INFINITY, x_lowest = 0;
      for (const auto& b : p)
        if (b.y() - f.radius < lowest) lowest = b.y() - f.radius, x_lowest = b.x();
      EXPECT_NEAR(lowest, ob.h_o, 1e-12) << "d_o = " << d_o;
      EXPECT_NEAR(x_lowest, 0.0, 1e-12) << "d_o = " << d_o;
    }
    (count % 2 ? odd : even) = true;
  }
  EXPECT_TRUE(odd && even) << "the cases cover odd and even bump counts";
}

TEST(Symmetry, FillLatticeRowsAreMirrorSymmetric) {
  // Every full row of the fill's loose lattice (stages.cpp lattice_sites) is mirror-symmetric about x = 0,
  // sites s = 1.02 d_max apart and at least s/2 from the side walls: the paper's width 50 d, the CI's 20 d
  // and widths that leave other remainders, with and without the obstacle (sites that would touch it are
  // left out on both sides alike). The top row is partial (it fills from the left while grains remain).
  const double s = 1.02 * 1.1;
  for (const double width : {50.0, 20.0, 20.5, 11.3, 7.0}) {
    for (const bool obstacle : {false, true}) {
      if (obstacle && width < 11) continue;
      const size_t count = (size_t)(10 * width);  // about ten rows, well inside the silo's capacity
      const Scene sc = make_scene({{"width", std::to_string(width)}, {"count", std::to_string(count)}},
                                  obstacle ? obstacle_block(6, 3) : "");
      double top = 0;
      const auto sites = lattice_sites(sc, 0.0, count, top);
      ASSERT_EQ(sites.size(), count);
      std::map<double, std::vector<Vec3>> rows;
      for (const auto& [x, y] : sites) rows[y].push_back(Vec3(x, y, 0));
      ASSERT_GE(rows.size(), 3u);
      rows.erase(std::prev(rows.end()));  // the partial top row
      double miss = 0;
      for (const auto& [y, row] : rows) {
        miss = std::max(miss, mirror_miss(row));
        for (const auto& p : row) EXPECT_LE(std::abs(p.x()), 0.5 * width - 0.5 * s + 1e-12) << "y = " << y;
        if (!obstacle) {
          for (size_t i = 1; i < row.size(); ++i) EXPECT_NEAR(row[i].x() - row[i - 1].x(), s, 1e-12) << "y = " << y;
        }
      }
      std::printf("[measured] W = %g%s: %zu full rows, largest mirror miss %.3g d\n", width,
                  obstacle ? " with the obstacle" : "", rows.size(), miss);
      EXPECT_LT(miss, 1e-12) << "W = " << width << (obstacle ? " with the obstacle" : "");
      EXPECT_GT(top, 0.0);
    }
  }
}

TEST(Symmetry, ObstacleMeasuredToItsCentreIsSymmetricToo) {
  ObstacleSpec ob;
  ob.diameter = 10;
  ob.h_o = 12;
  ob.bump_diameter = 0.3;
  ob.reference = HoReference::centre;
  const FixedGrains f = make_obstacle(ob, 1.2);
  EXPECT_LT(mirror_miss(bumps_of(f)), 1e-12);
  double lowest = INFINITY;
  for (size_t i = 0; i < f.size(); ++i) lowest = std::min(lowest, f.pos.y(i) - f.radius);
  EXPECT_NEAR(lowest, ob.h_o - 0.5 * ob.diameter, 1e-12);  // the centre at h_o: its lowest point d_o / 2 below
}

}  // namespace
