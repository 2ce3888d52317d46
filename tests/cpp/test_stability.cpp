// Hard cases stay finite, bounded and conservative (label `stability`).
//
// "Bounded": the largest overlap stays below integration.max_overlap (5 % of d) and below the
// analytic peak of the collision that drives it. "Conservative": the mechanical energy (kinetic,
// rotational, gravitational, and the elastic energy of the normal springs) does not rise.
//
// The tangential springs are kept apart. In the model (Silbert et al. 2001, as LAMMPS'
// gran/hooke/history), a sliding contact's history is reset to shear = -(F_t + m_e gamma_t v_t) / k_t,
// which includes the dashpot term: at the onset of a fast slide the "stored" 1/2 k_t |shear|^2 jumps
// up with no work done (measured: up to 0.4 in a box whose energy is ~100), and a spring can later
// hand (part of) it back to the grains (measured: rises of K + P + E_n up to 0.04 between samples 10
// steps apart). Neither sum is monotonic in this model; what holds, to round-off, is that
// K + P + E_n never rises by more than the tangential springs hold. That is what is tested.
// Measured values are printed ("[measured] ...").
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>

#include "fixture.hpp"
#include "stages/stages.hpp"
#include "io/state_io.hpp"

using namespace silo;
using namespace silo::test;

namespace {

// Small systems (at most a few hundred grains): one thread is faster, and much faster on a loaded
// machine. Thread-count independence is the determinism suite's job.
const bool one_thread = (omp_set_num_threads(1), true);

constexpr double kn = 1e6, gn = 200, bound = 0.05;

double mass_of(double d) { return M_PI / 6 * d * d * d; }

Scene make_scene(std::initializer_list<std::pair<const char*, std::string>> edits, const std::string& extra = "") {
  std::string t = base_scene_text();
  for (auto& [k, v] : edits) t = edited(t, k, v);
  return scene_from(t + extra);
}

// Peak overlap of a head-on impact at speed v with effective mass m_e (damped oscillator of Eq. 1).
double peak_overlap(double v, double m_e) {
  const double beta = 0.5 * gn, w = std::sqrt(kn / m_e - beta * beta), t = std::atan2(w, beta) / w;
  return v / w * std::exp(-beta * t) * std::sin(w * t);
}

struct Energy {
  double kinetic = 0, potential = 0, elastic = 0, tangential = 0;
  double total() const { return kinetic + potential + elastic; }
};

// The mechanical energy of the whole system, computed from the state alone (not from the solver's
// bookkeeping): 1/2 m v^2 + 1/2 I w^2 + m g y + 1/2 k_n delta^2 per contact (grain-grain, bumps,
// walls, base and aperture edges); and, apart, 1/2 k_t |shear|^2 per stored tangential history.
Energy energy(const Simulation& sim) {
  const Scene& sc = sim.scene();
  const auto s = sim.grains_by_id();
  const size_t n = s.position.size();
  const double Ly = sc.recirculation.height();
  Energy e;
  const SpringDashpot grain_law = make_law<SpringDashpot>(sc.contact);
  auto spring = [&](double delta, double R_e) {
    if (delta > 0) e.elastic += grain_law.stored_energy(delta, R_e, Vec3::Zero());
  };
  for (size_t i = 0; i < n; ++i) {
    const double m = mass_of(s.diameter[i]) * sc.grains.density, R = 0.5 * s.diameter[i];
    const Vec3 x = s.position[i];
    e.kinetic += 0.5 * m * s.velocity[i].squaredNorm() + 0.5 * 0.4 * m * R * R * s.omega[i].squaredNorm();
    e.potential += m * sc.gravity * x.y();
    for (size_t j = i + 1; j < n; ++j) {
      Vec3 r = x - s.position[j];
      if (r.y() > 0.5 * Ly) r.y() -= Ly;
      if (r.y() < -0.5 * Ly) r.y() += Ly;
      const double Rj = 0.5 * s.diameter[j];
      spring(R + Rj - r.norm(), R * Rj / (R + Rj));
    }
    const auto& b = sim.obstacle_grains();
    for (size_t k = 0; k < b.size(); ++k) {
      const double delta = R + b.radius - (x - b.pos.get(k)).norm();
      if (delta > 0) e.elastic += make_law<SpringDashpot>(sc.obstacle->law).stored_energy(delta, R * b.radius / (R + b.radius), Vec3::Zero());
    }
    // The walls, the base and its aperture's rims: the solver's own surface objects.
    for (const Surface& w : sim.surfaces()) {
      SurfaceContact c;
      if (w.shape.contact(x, R, sim.outlet_open(), c))
        e.elastic += make_law<SpringDashpot>(w.law).stored_energy(c.overlap, R, Vec3::Zero());
    }
  }
  // A history with a bump (ids N + index) stores the obstacle's law's energy.
  for (const auto& p : sim.pair_histories())
    e.tangential += (p.hi >= (int64_t)n ? make_law<SpringDashpot>(sc.obstacle->law) : grain_law).stored_energy(0, 0, p.shear);
  for (const auto& [name, shear] : sim.surface_histories())
    for (const auto& sh : shear) e.tangential += make_law<SpringDashpot>(sc.surface(name).law).stored_energy(0, 0, sh);
  return e;
}

double total_mass(const Simulation& sim) {
  double m = 0;
  for (double d : sim.grains_by_id().diameter) m += mass_of(d);
  return m;
}

// Every grain finite and inside the silo's walls (to within the overlap bound); y inside the
// periodic box.
void expect_inside(const Simulation& sim, const char* where) {
  const Scene& sc = sim.scene();
  const auto s = sim.grains_by_id();
  const double t = sc.silo.thickness, hw = 0.5 * sc.silo.width;
  for (size_t i = 0; i < s.position.size(); ++i) {
    const Vec3 x = s.position[i];
    const double R = 0.5 * s.diameter[i];
    ASSERT_TRUE(x.allFinite() && s.velocity[i].allFinite() && s.omega[i].allFinite()) << where << ": grain " << i;
    EXPECT_GE(x.z(), R - bound) << where << ": grain " << i << " through the front wall";
    EXPECT_LE(x.z(), t - R + bound) << where << ": grain " << i << " through the rear wall";
    EXPECT_GE(x.x(), -hw + R - bound) << where << ": grain " << i << " through a side wall";
    EXPECT_LE(x.x(), hw - R + bound) << where << ": grain " << i << " through a side wall";
    EXPECT_GE(x.y(), sc.recirculation.exit_y) << where << ": grain " << i;
    EXPECT_LT(x.y(), sc.recirculation.top_y) << where << ": grain " << i;
  }
}

// Runs `steps` steps in chunks of `every`, checking after each chunk that the mechanical energy did
// not rise and the overlap stayed bounded. The energy K + P + E_n may rise only by what the tangential
// springs can hand back: the larger of their stores at the two samples (see the top of the file);
// beyond that, a rise is an error. Round-off: 1e-12 of the energy scale (measured rises beyond the
// store: 1e-13). With gamma_t = 0 the store is the true elastic energy of the tangential springs, and
// then the full energy K + P + E_n + E_t never rises (ClosedBoxFullEnergyWithoutTangentialDashpot).
struct EnergyWatch {
  double first = 0, last = 0, worst_excess = -1e300, worst_overlap = 0, worst_raw_rise = 0,
         worst_rise_with_tangential = 0;
  long rises = 0, samples = 0;
};

std::string describe(const EnergyWatch& ew) {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "energy %.6f -> %.6f over %ld samples, %ld rises beyond the tangential store (largest rise %.3g, "
                "%.3g beyond the store; of K + P + E_n + E_t %.3g)",
                ew.first, ew.last, ew.samples, ew.rises, ew.worst_raw_rise, ew.worst_excess,
                ew.worst_rise_with_tangential);
  return buf;
}

EnergyWatch watch_energy(Simulation& sim, long steps, long every, const std::function<void()>& after_sample = {}) {
  EnergyWatch ew;
  Energy e0 = energy(sim);
  ew.first = e0.total();
  const double scale = std::abs(e0.kinetic) + std::abs(e0.potential) + e0.elastic + e0.tangential;
  for (long done = 0; done < steps; done += every) {
    sim.step(every);
    ew.worst_overlap = std::max(ew.worst_overlap, sim.max_overlap());
    const Energy e1 = energy(sim);
    const double rise = e1.total() - e0.total();
    const double excess = rise - std::max(e0.tangential, e1.tangential) - 1e-12 * scale;
    if (excess > 0) ++ew.rises;
    ++ew.samples;
    ew.worst_excess = std::max(ew.worst_excess, excess + 1e-12 * scale);
    ew.worst_raw_rise = std::max(ew.worst_raw_rise, rise);
    ew.worst_rise_with_tangential = std::max(ew.worst_rise_with_tangential, rise + e1.tangential - e0.tangential);
    e0 = e1;
    if (after_sample) after_sample();
  }
  ew.last = e0.total();
  return ew;
}

// --- A grain wedged between the front wall and the obstacle's bumps ---------------------------------

// An obstacle nearly as wide as the silo (d_o = 5.6 in W = 6, 0.2 d from each side wall) in a thin
// silo (t = 1.12): two stacks of grains (1.0 and 1.1) dropped into the narrowing gaps between the
// bumps and the side walls, moving towards the front wall. Grains get wedged between the front wall,
// the bumps and the side walls under the weight of those above; the run must stay bounded and
// dissipative. The test also checks that it exercised the case: summed over the samples, grains
// spent at least 0.2 time units touching bumps while within 0.01 d of the front wall. (The bumps'
// layers make pockets that centre a grain between the walls, 0.005 to 0.06 d from each for these
// sizes: a grain pressed flat against the wall while on the bumps is the exception, not the rule.)
void wedge(const std::string& front_mu) {
  Simulation sim(make_scene({{"front", front_mu}, {"width", "6"}, {"thickness", "1.12"}}, obstacle_block(5.6, 1.0)));
  const double yc = 1.0 + 2.8, envelope = 2.8;
  std::vector<GrainInit> init;
  for (int i = 0; i < 8; ++i) {  // two stacks, one above each gap
    const double d = i % 4 < 2 ? 1.1 : 1.0, side = i % 2 ? -1 : 1;
    init.push_back({{side * 2.4, 6.2 + 1.15 * (i / 2), 0.5 * d + 0.005}, {0, -0.5, -0.2}, Vec3::Zero(), d});
  }
  sim.set_grains(grains(init));
  const auto& b = sim.obstacle_grains();
  const long every = 10;
  long wedged_samples = 0;  // (grain, sample) pairs touching the front wall and a bump at once
  double closest = 1e9;
  auto look = [&]() {
    const auto s = sim.grains_by_id();
    for (size_t i = 0; i < s.position.size(); ++i) {
      const Vec3 x = s.position[i];
      const double R = 0.5 * s.diameter[i];
      bool bump = false;
      for (size_t k = 0; k < b.size() && !bump; ++k) bump = (x - b.pos.get(k)).norm() < R + b.radius;
      wedged_samples += bump && x.z() < R + 0.01;
      closest = std::min(closest, std::hypot(x.x(), x.y() - yc) - R);
    }
  };
  const auto ew = watch_energy(sim, 40000, every, look);  // 4 time units
  const double wedged_time = wedged_samples * every * sim.scene().integration.dt;
  std::printf(
      "[measured] wedge (front mu %s): max overlap %.3g (bound %.2g), %s, final kinetic energy %.3g, grains wedged "
      "between the front wall and the bumps for %.2f time units in all; closest grain surface %.4f from the axis "
      "(envelope %.2f)\n",
      front_mu.c_str(), ew.worst_overlap, bound, describe(ew).c_str(), sim.kinetic_energy(), wedged_time, closest,
      envelope);
  EXPECT_LT(ew.worst_overlap, 0.01);  // dropped from a few d: peak overlaps ~ 3 sqrt(m / k_n) = 0.002
  EXPECT_EQ(ew.rises, 0);
  EXPECT_LT(ew.last, ew.first);
  EXPECT_GT(closest, envelope - 0.05);  // no grain pushed into the obstacle
  EXPECT_GT(wedged_time, 0.2);
  expect_inside(sim, "wedge");
}

TEST(Wedge, GrainBetweenFrontWallAndObstacleSmooth) { wedge("0.0"); }
TEST(Wedge, GrainBetweenFrontWallAndObstacleRough) { wedge("0.4"); }

// --- High-speed impacts ------------------------------------------------------------------------

// Distance from a grain's centre to the solid base (the half-lines y = 0, |x| >= D/2).
double base_clearance(const Vec3& x, double half_aperture) {
  if (std::abs(x.x()) >= half_aperture) return std::abs(x.y());
  return std::hypot(std::abs(x.x()) - half_aperture, x.y());
}

struct Impact {
  double worst_overlap = 0, clearance = 1e9;
  Energy before, after;
  Vec3 v_after;
};

// Drives one grain (the heaviest, d = 1.1, the largest overlap) at `v` and runs until it has left
// every contact for good (`steps`), tracking its overlap and its distance from the base.
Impact drive(Simulation& sim, const Vec3& x, const Vec3& v, long steps) {
  sim.set_grains(grains({{x, v, Vec3::Zero(), 1.1}}));
  Impact r;
  r.before = energy(sim);
  for (long s = 0; s < steps; ++s) {
    sim.step(1);
    r.worst_overlap = std::max(r.worst_overlap, sim.max_overlap());
    const auto g = sim.grains_by_id();
    r.clearance = std::min(r.clearance, base_clearance(g.position[0], 0.5 * sim.scene().silo.aperture));
  }
  EXPECT_EQ(sim.contact_count(), 0);
  r.after = energy(sim);
  r.v_after = sim.grains_by_id().velocity[0];
  return r;
}

// 50 sqrt(g d) into an aperture edge, three ways: horizontally into the corner from inside the
// aperture, straight down onto it, and along the corner's normal. The peak overlap against a fixed
// surface (m_e = m) is at most peak_overlap(50, m) = 0.037 < 0.05: the run must go on, the overlap
// stay below that peak, and the energy after the bounce not exceed the energy before.
TEST(HighSpeed, IntoApertureEdge) {
  const double v = 50, R = 0.55, a = 2.0, m = mass_of(1.1), peak = peak_overlap(v, m);
  ASSERT_LT(peak, bound);
  struct Case {
    const char* name;
    Vec3 x, v;
  };
  const Vec3 dir = Vec3(-0.6, 0.8, 0);  // a normal of the right corner
  const std::vector<Case> cases = {
      {"horizontal at y = 0.3", {a - std::sqrt(R * R - 0.09) - 0.01, 0.3, 0.6}, {v, 0, 0}},
      {"down onto the corner, centre 0.25 inside", {a - 0.25, std::sqrt(R * R - 0.0625) + 0.01, 0.6}, {0, -v, 0}},
      {"along the corner's normal", Vec3(a, 0, 0.6) + (R + 0.01) * dir, -v * dir},
  };
  for (const auto& c : cases) {
    Simulation sim(make_scene({}));
    sim.set_outlet_open(true);
    Impact r;
    ASSERT_NO_THROW(r = drive(sim, c.x, c.v, 100));
    std::printf(
        "[measured] 50 sqrt(gd) %s: max overlap %.5f (analytic peak %.5f, bound %.2f), closest approach to the "
        "base %.4f (R = %.2f), energy %.4f -> %.4f (ratio %.4f), v after (%.3f, %.3f)\n",
        c.name, r.worst_overlap, peak, bound, r.clearance, R, r.before.total(), r.after.total(),
        (r.after.total() - r.after.potential) / (r.before.total() - r.before.potential), r.v_after.x(), r.v_after.y());
    EXPECT_LT(r.worst_overlap, peak * 1.02);  // the discrete peak: within 2 % of the continuous one
    EXPECT_GT(r.clearance, R - peak * 1.02);
    EXPECT_LT(r.after.total(), r.before.total());
    EXPECT_TRUE(r.v_after.allFinite());
  }
}

// 50 sqrt(g d) into the obstacle, head-on from the side at mid-height and at the front wall.
TEST(HighSpeed, IntoTheObstacle) {
  const double v = 50, R = 0.55, m = mass_of(1.1), peak = peak_overlap(v, m);
  for (double z : {0.6, 0.55}) {
    Simulation sim(make_scene({{"front", "0.4"}}, obstacle_block(3.0, 2.0)));
    const double yc = 3.5, envelope = 1.5;
    Impact r;
    double closest = 1e9;
    sim.set_grains(grains({{{-envelope - R - 0.2, yc + 0.1, z}, {v, 0, 0}, Vec3::Zero(), 1.1}}));
    r.before = energy(sim);
    for (int s = 0; s < 200; ++s) {
      sim.step(1);
      r.worst_overlap = std::max(r.worst_overlap, sim.max_overlap());
      const Vec3 x = sim.grains_by_id().position[0];
      closest = std::min(closest, std::hypot(x.x(), x.y() - yc));
    }
    r.after = energy(sim);
    const Vec3 va = sim.grains_by_id().velocity[0];
    std::printf(
        "[measured] 50 sqrt(gd) into the obstacle at z = %.2f: max overlap %.5f (single-bump peak %.5f), closest "
        "centre %.4f from the axis (envelope + R = %.2f), energy %.4f -> %.4f, v after (%.3f, %.3f, %.3f)\n",
        z, r.worst_overlap, peak, closest, envelope + R, r.before.total(), r.after.total(), va.x(), va.y(), va.z());
    EXPECT_LT(r.worst_overlap, bound);
    EXPECT_GT(closest, envelope);  // the centre never inside the obstacle's envelope
    EXPECT_LT(va.x(), 0);          // bounced back
    EXPECT_LT(r.after.total(), r.before.total());
    expect_inside(sim, "obstacle impact");
  }
}

// The smallest and largest grains head-on at 50 sqrt(g d) relative: the lightest pair of unequal
// grains, m_e = m(0.9) m(1.1) / (m(0.9) + m(1.1)).
TEST(HighSpeed, SmallestIntoLargest) {
  Simulation sim(make_scene({{"gravity", "0"}}));
  const double m1 = mass_of(0.9), m2 = mass_of(1.1), m_e = m1 * m2 / (m1 + m2), peak = peak_overlap(50, m_e);
  sim.set_grains(
      grains({{{-0.51, 10, 0.6}, {25, 0, 0}, Vec3::Zero(), 0.9}, {{0.51, 10, 0.6}, {-25, 0, 0}, Vec3::Zero(), 1.1}}));
  const Energy e0 = energy(sim);
  double worst = 0;
  for (int s = 0; s < 120; ++s) {
    sim.step(1);
    worst = std::max(worst, sim.max_overlap());
  }
  const Energy e1 = energy(sim);
  const auto g = sim.grains_by_id();
  std::printf("[measured] 0.9 into 1.1 at 50: max overlap %.5f (analytic %.5f), energy %.4f -> %.4f, momentum %.3g\n",
              worst, peak, e0.total(), e1.total(),
              m1 * g.velocity[0].x() + m2 * g.velocity[1].x() - (25 * m1 - 25 * m2));
  EXPECT_GT(worst, 0.9 * peak);  // it did collide
  EXPECT_LT(worst, 1.02 * peak);
  EXPECT_LT(e1.total(), e0.total());
  EXPECT_NEAR(m1 * g.velocity[0].x() + m2 * g.velocity[1].x(), 25 * m1 - 25 * m2, 1e-10);
}

// Beyond the bound the solver stops with a message naming the step, the overlap and the contact.
// At 100 sqrt(g d) head-on, the analytic peak overlap is ~0.07 > 0.05.
TEST(HighSpeed, OverlapBeyondBoundStopsWithAClearMessage) {
  struct Case {
    const char* name;
    std::string extra;
    std::vector<GrainInit> grains;
    std::vector<std::string> must_name;
  };
  const std::vector<Case> cases = {
      {"pair",
       "",
       {{{-1.0, 10, 0.6}, {100, 0, 0}, Vec3::Zero(), 1.1}, {{1.0, 10, 0.6}, {-100, 0, 0}, Vec3::Zero(), 1.1}},
       {"grain 0", "grain 1"}},
      {"obstacle",
       obstacle_block(3.0, 2.0),
       {{{-2.2, 3.5, 0.6}, {140, 0, 0}, Vec3::Zero(), 1.1}},
       {"grain 0", "obstacle bump"}},
      {"side wall", "", {{{4.0, 10, 0.6}, {100, 0, 0}, Vec3::Zero(), 1.1}}, {"grain 0"}},
  };
  for (const auto& c : cases) {
    Simulation sim(make_scene({}, c.extra));
    sim.set_grains(grains(c.grains));
    std::string msg;
    try {
      sim.step(1000);
    } catch (const RunError& e) {
      msg = e.what();
    }
    std::printf("[measured] %s at 100: \"%s\"\n", c.name, msg.c_str());
    ASSERT_FALSE(msg.empty()) << c.name << ": no RunError";
    EXPECT_NE(msg.find("exceeds integration.max_overlap = 0.05"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at step"), std::string::npos) << msg;
    for (const auto& w : c.must_name) EXPECT_NE(msg.find(w), std::string::npos) << c.name << ": " << msg;
  }
}

// The same for the base: the message must name the grain, as for the other walls.
TEST(HighSpeed, BaseOverlapBeyondBoundNamesTheGrain) {
  Simulation sim(make_scene({}));
  sim.set_grains(grains({{{3.5, 1.0, 0.6}, {0, -100, 0}, Vec3::Zero(), 1.1}}));
  std::string msg;
  try {
    sim.step(1000);
  } catch (const RunError& e) {
    msg = e.what();
  }
  std::printf("[measured] base at 100: \"%s\"\n", msg.c_str());
  ASSERT_FALSE(msg.empty()) << "no RunError";
  EXPECT_NE(msg.find("exceeds integration.max_overlap = 0.05"), std::string::npos) << msg;
  EXPECT_NE(msg.find("grain 0"), std::string::npos) << msg;
}

// --- Smallest and largest grains together, a tall settled column ------------------------------------

// A closed box filled with only the extreme sizes, 0.9 and 1.1 alternating, dropped from a loose lattice
// with random velocities: it settles with the overlap bounded, nothing escapes, energy never rises.
TEST(Packing, SmallestAndLargestGrainsSettle) {
  Simulation sim(make_scene({{"front", "0.4"}, {"rear", "0.4"}}));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<GrainInit> g;
  for (int row = 0; row < 10; ++row)
    for (int col = 0; col < 8; ++col) {
      const double d = (row + col) % 2 ? 0.9 : 1.1;
      g.push_back({{-4.375 + 1.25 * col, 0.7 + 1.25 * row, 0.6 + 0.04 * u(rng)},
                   {0.5 * u(rng), 0.5 * u(rng), 0.2 * u(rng)},
                   Vec3::Zero(),
                   d});
    }
  sim.set_grains(grains(g));
  const double mass0 = total_mass(sim);
  const auto ew = watch_energy(sim, 80000, 20);  // 8 time units
  // The heaviest static load: at most the weight of everything on one contact (a loose upper bound).
  const double static_bound = mass0 / kn;
  std::printf(
      "[measured] 0.9/1.1 pack of %zu: max overlap %.3g while settling, %.3g at rest (total weight / k_n = %.3g), "
      "%s, final kinetic energy per grain %.3g, contacts %ld\n",
      g.size(), ew.worst_overlap, sim.max_overlap(), static_bound, describe(ew).c_str(),
      sim.kinetic_energy() / g.size(), sim.contact_count());
  EXPECT_LT(ew.worst_overlap, bound);
  EXPECT_EQ(ew.rises, 0);
  EXPECT_LT(sim.max_overlap(), static_bound);  // settled: no overlap beyond the static load
  // Settled: from ~0.1 per grain (thrown and falling) to < 1e-2 (measured over 8 seeds: 3e-6 to 1.6e-3;
  // what still moves rolls, unresisted, on the free surface).
  EXPECT_LT(sim.kinetic_energy() / g.size(), 1e-2);
  EXPECT_EQ(sim.grain_count(), g.size());
  EXPECT_DOUBLE_EQ(total_mass(sim), mass0);
  expect_inside(sim, "0.9/1.1 pack");
  for (const auto& x : sim.grains_by_id().position) EXPECT_GT(x.y(), 0.4) << "a grain below the closed base";
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() / ("silo-stab-" + std::to_string(::getpid()) + "-" +
                                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

// A tall narrow column filled and settled by the fill stage (run_fill), then left under its own weight
// for 4 time units: the overlap stays within the bound and below the whole weight's, the energy does
// not rise, and the column does not sink. A random packing declared at rest by the fill's kinetic
// energy threshold is not frozen, though: a grain perched on two others can roll off (the model has
// no rolling resistance) and set off a small rearrangement. Over 12 fills (W = 4, 90 or 120 grains,
// seeds 7 to 12) the centre of mass moved by at most 1.0e-3 d in a 5-unit window, the median grain by
// at most 8e-5 d; the bounds below (1e-2 d and 1e-3 d) leave a margin of ten. The strict no-creep test
// is the crystalline column below, whose packing has no such events.
TEST(Packing, TallFilledColumnDoesNotSink) {
  TempDir dir;
  std::string t = base_scene_text();
  t = with(t, "count", "100");
  t = with(t, "width", "4");
  t = with(t, "aperture", "2");
  t = with(t, "top_y", "45");
  const Scene sc = scene_from(t);
  const FillReport rep = run_fill(sc, dir / "fill.h5");
  const State st = read_state(dir / "fill.h5");
  Simulation sim = resume(sc, st, dir / "fill.h5");
  const double weight = total_mass(sim) * sc.gravity;
  std::printf("[measured] fill of %ld grains in W = 4: height %.2f, max overlap %.3g, %.1f time units\n", rep.grains,
              rep.fill_height, rep.max_overlap, rep.simulated_time);
  EXPECT_GT(rep.fill_height, 20);  // a tall column: ~ 25 d for a width of 4 d
  EXPECT_LT(rep.max_overlap, bound);
  EXPECT_LT(rep.max_overlap, weight / kn);  // no contact carries more than the whole weight
  sim.step(10000);
  const auto a = sim.grains_by_id();
  const auto ew = watch_energy(sim, 40000, 50);
  const auto b = sim.grains_by_id();
  std::vector<double> moved;
  double com_a = 0, com_b = 0, m = 0;
  for (size_t i = 0; i < a.position.size(); ++i) {
    moved.push_back((b.position[i] - a.position[i]).norm());
    const double mi = mass_of(a.diameter[i]);
    com_a += mi * a.position[i].y(), com_b += mi * b.position[i].y(), m += mi;
  }
  std::sort(moved.begin(), moved.end());
  const size_t n = moved.size();
  const long over = std::count_if(moved.begin(), moved.end(), [](double x) { return x > 1e-4; });
  std::printf(
      "[measured] filled column over 4 time units: max overlap %.3g (whole weight / k_n = %.3g); centre of mass "
      "moved %.3g; median grain moved %.3g, the largest %.3g, %ld of %zu grains more than 1e-4; %s\n",
      ew.worst_overlap, weight / kn, (com_b - com_a) / m, moved[n / 2], moved[n - 1], over, n, describe(ew).c_str());
  EXPECT_LT(ew.worst_overlap, weight / kn);
  EXPECT_LT(std::abs(com_b - com_a) / m, 1e-2);
  EXPECT_LT(moved[n / 2], 1e-3);
  EXPECT_EQ(ew.rises, 0);
  expect_inside(sim, "filled column");
}

// A crystalline column: 32 rows of d = 1 grains, alternately 4 and 3 per row, in W = 4.002 (the rows
// of 4 touch the side walls once loaded), built with small gaps and left to settle under its weight.
// After 1.5 time units nothing moves: over the next 4 time units (4e4 steps) no grain moves by more
// than 1e-6 d (measured: 3e-8). The largest overlap is the static load's: at most the whole weight / k_n, at least the
// weight per bottom grain / k_n.
TEST(Packing, TallCrystalColumnDoesNotCreep) {
  Simulation sim(make_scene({{"width", "4.002"}, {"aperture", "2"}, {"top_y", "45"}}));
  std::vector<GrainInit> g;
  const double s = 1.0005, dy = s * std::sqrt(3.0) / 2;
  for (int row = 0; row < 32; ++row) {
    const int per = row % 2 ? 3 : 4;
    for (int k = 0; k < per; ++k)
      g.push_back({{(k - 0.5 * (per - 1)) * s, 0.5 + 1e-3 + row * dy, 0.6}, Vec3::Zero(), Vec3::Zero(), 1.0});
  }
  sim.set_grains(grains(g));
  sim.step(15000);
  const auto a = sim.grains_by_id();
  const auto ew = watch_energy(sim, 40000, 100);
  const auto b = sim.grains_by_id();
  double creep = 0, speed = 0, top_a = 0, top_b = 0;
  for (size_t i = 0; i < a.position.size(); ++i) {
    creep = std::max(creep, (b.position[i] - a.position[i]).norm());
    speed = std::max(speed, b.velocity[i].norm());
    top_a = std::max(top_a, a.position[i].y()), top_b = std::max(top_b, b.position[i].y());
  }
  const double weight = total_mass(sim);
  std::printf(
      "[measured] crystal column of %zu grains, %.2f d tall: max overlap %.4g (whole weight / k_n %.4g, weight per "
      "bottom grain / k_n %.4g), largest displacement over 4 time units %.3g, largest speed %.3g, top moved %.3g; %s\n",
      g.size(), top_b + 0.5, ew.worst_overlap, weight / kn, weight / 4 / kn, creep, speed, top_b - top_a,
      describe(ew).c_str());
  EXPECT_LT(creep, 1e-6);
  EXPECT_LT(speed, 1e-6);
  EXPECT_LT(ew.worst_overlap, weight / kn);
  EXPECT_GT(ew.worst_overlap, 0.5 * weight / 4 / kn);
  EXPECT_EQ(ew.rises, 0);
  EXPECT_EQ(sim.grain_count(), g.size());
  expect_inside(sim, "crystal column");
}

// --- A long recirculating run ------------------------------------------------------------------

// A small silo (W = 10, D = 6) discharging through its aperture and recirculating for 12 time units
// (measured: 60 crossings of the outlet with the obstacle, 96 without): no grain lost or escaped
// through a wall, count and mass constant, every value finite, the overlap bounded.
void recirculate(const std::string& walls_mu, bool obstacle) {
  std::string t = base_scene_text();
  t = with_mu(t, "front", walls_mu);
  t = with_mu(t, "rear", walls_mu);
  t = with(t, "aperture", "6");  // 6 d: well clear of clogging
  t = with(t, "top_y", "16");
  const Scene sc = scene_from(t + (obstacle ? obstacle_block(1.5, 3.0) : ""));
  Simulation sim(sc);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<GrainInit> g;
  for (int row = 0; row < 8; ++row)
    for (int col = 0; col < 8; ++col) {
      const double d = 0.9 + 0.2 * u(rng), y = 5.6 + 1.2 * row;
      g.push_back({{-4.2 + 1.2 * col, y, 0.6 + 0.04 * (u(rng) - 0.5)}, Vec3::Zero(), Vec3::Zero(), d});
    }
  sim.set_outlet_open(true);
  sim.set_grains(grains(g));
  const double mass0 = total_mass(sim);
  double worst = 0;
  for (int chunk = 0; chunk < 60; ++chunk) {
    sim.step(2000);
    worst = std::max(worst, sim.max_overlap());
    ASSERT_EQ(sim.grain_count(), g.size());
    expect_inside(sim, "recirculation");
    if (::testing::Test::HasFailure()) return;
  }
  std::printf(
      "[measured] recirculation (walls mu %s, obstacle %d): %zu grains, %lld crossings of the outlet in %.0f time "
      "units, "
      "max overlap %.3g, mass %.12f -> %.12f\n",
      walls_mu.c_str(), obstacle, g.size(), (long long)sim.outflow_count(), sim.time(), worst, mass0, total_mass(sim));
  // It flowed and recirculated: a grain that crossed the outlet fell to exit_y and re-entered at the top
  EXPECT_GE(sim.outflow_count(), (long)g.size() / 2);
  EXPECT_LT(worst, bound);
  EXPECT_DOUBLE_EQ(total_mass(sim), mass0);
}

TEST(LongRun, RecirculatingSmoothWallsWithObstacle) { recirculate("0.0", true); }
TEST(LongRun, RecirculatingRoughWalls) { recirculate("0.4", false); }

// A closed dissipative box (outlet closed): grains thrown about with friction everywhere and an
// obstacle; the mechanical energy, sampled every 10 steps for 5 time units, never rises by more than
// the tangential springs hold (measured over five seeds: by at most 3e-13 more).
void closed_box(const std::string& gamma_t, bool with_tangential) {
  Simulation sim(make_scene({{"front", "0.4"}, {"rear", "0.4"}, {"gamma_t", gamma_t}}, obstacle_block(2.0, 3.0)));
  sim.set_outlet_open(false);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<GrainInit> g;
  for (int row = 0; row < 6; ++row)
    for (int col = 0; col < 8; ++col) {
      const double y = 0.7 + 1.25 * row + (row >= 2 ? 4.0 : 0.0);  // rows 2.. above the obstacle (y 3..5)
      g.push_back({{-4.375 + 1.25 * col, y, 0.6 + 0.04 * u(rng)},
                   {2 * u(rng), 2 * u(rng), 0.5 * u(rng)},
                   {3 * u(rng), 3 * u(rng), 3 * u(rng)},
                   1.0 + 0.1 * u(rng)});
    }
  sim.set_grains(grains(g));
  const double mass0 = total_mass(sim);
  const auto ew = watch_energy(sim, 50000, 10);
  std::printf("[measured] closed box (gamma_t %s), %zu grains: %s, max overlap %.3g\n", gamma_t.c_str(), g.size(),
              describe(ew).c_str(), ew.worst_overlap);
  EXPECT_EQ(ew.rises, 0);
  if (with_tangential) {
    EXPECT_LT(ew.worst_rise_with_tangential, 1e-12 * 300);
  }
  EXPECT_LT(ew.last, ew.first);
  EXPECT_LT(ew.worst_overlap, bound);
  EXPECT_EQ(sim.outflow_count(), 0);
  EXPECT_DOUBLE_EQ(total_mass(sim), mass0);
  expect_inside(sim, "closed box");
}

TEST(LongRun, ClosedBoxEnergyNeverRises) { closed_box("200", false); }

// Without the tangential dashpot the history holds only what was stored by work, and then the full
// energy K + P + E_n + E_t of the closed box never rises beyond round-off (1e-12 of its ~300).
TEST(LongRun, ClosedBoxFullEnergyWithoutTangentialDashpot) { closed_box("0", true); }

}  // namespace
