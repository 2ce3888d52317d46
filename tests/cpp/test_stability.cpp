// Hard cases stay finite, bounded and conservative (label `stability`).
//
// "Bounded": the largest overlap stays below integration.max_overlap (5 % of d) and below the
// analytic peak of the collision that drives it. "Conservative": the mechanical energy (kinetic,
// rotational, gravitational, and the elastic energy of the normal springs) does not rise.
//
// The tangential springs are left out of that sum on purpose. In the model (Silbert et al. 2001, as
// LAMMPS' gran/hooke/history), a sliding contact's history is reset to
// shear = -(F_t + m_e gamma_t v_t) / k_t, which includes the dashpot term: at the onset of a fast
// slide the "stored" 1/2 k_t |shear|^2 jumps up without any work having been done (measured: up to
// 0.2 in a box whose energy is ~100). That bookkeeping quantity is printed for the record
// ("with tangential springs") but not held to monotonicity. Measured values are printed
// ("[measured] ...").
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "fixture.hpp"
#include "stages.hpp"
#include "state_io.hpp"

using namespace silo;
using namespace silo::test;

namespace {

// Small systems (at most a few hundred grains): one thread is faster, and much faster on a loaded
// machine. Thread-count independence is the determinism suite's job.
const bool one_thread = (omp_set_num_threads(1), true);

constexpr double kn = 1e6, gn = 200, kt = 2e6 / 7, bound = 0.05;

double mass_of(double d) { return M_PI / 6 * d * d * d; }

Scene make_scene(std::initializer_list<std::pair<const char*, std::string>> edits, const std::string& extra = "") {
  std::string t = base_scene_text();
  for (auto& [k, v] : edits) t = with(t, k, v);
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
  const double t = sc.silo.thickness, hw = 0.5 * sc.silo.width, a = 0.5 * sc.silo.aperture;
  const double Ly = sc.recirculation.height();
  Energy e;
  auto spring = [&](double delta) {
    if (delta > 0) e.elastic += 0.5 * sc.contact.k_n * delta * delta;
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
      spring(R + 0.5 * s.diameter[j] - r.norm());
    }
    const auto& b = sim.obstacle_grains();
    for (size_t k = 0; k < b.size(); ++k) spring(R + b.radius - (x - b.pos.get(k)).norm());
    spring(R - x.z());
    spring(x.z() + R - t);
    spring(x.x() + R - hw);
    spring(R - hw - x.x());
    if (!sim.outlet_open() || std::abs(x.x()) >= a) spring(R - std::abs(x.y()));
    else spring(R - std::hypot(std::abs(x.x()) - a, x.y()));
  }
  for (const auto& p : sim.pair_histories()) e.tangential += 0.5 * sc.contact.k_t * p.shear.squaredNorm();
  for (const auto& w : sim.wall_histories())
    for (const auto& sh : w) e.tangential += 0.5 * sc.contact.k_t * sh.squaredNorm();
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

// Runs `steps` steps in chunks of `every`, checking after each chunk that the mechanical energy did not
// rise and the overlap stayed bounded. Allowed between two samples:
//  - velocity Verlet's energy error of a contact, which oscillates with amplitude (w dt)^2 / 8 of the
//    contact's energy, w the stiffest contact's frequency: (w dt)^2 / 4 of the elastic energy at the
//    two samples (0.013 of it at the paper's dt);
//  - a floor of 1e-9 of the energy scale: a grain sliding for a long time over the frictional bumps of
//    the obstacle gains ~1e-11 per step, 1e-9 per 100-step sample, from the integrator's truncation
//    (it disappears with a frictionless obstacle); round-off alone is ~1e-13 here.
// The energy dissipated by one collision is ~1e7 times that floor.
struct EnergyWatch {
  double first = 0, last = 0, worst_rise = 0, worst_overlap = 0, worst_raw_rise = 0, worst_rise_with_tangential = 0;
  long rises = 0, samples = 0;
};
std::string describe(const EnergyWatch& ew) {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "energy %.6f -> %.6f over %ld samples, %ld rises beyond the allowance (largest raw rise %.3g; with "
                "tangential springs %.3g)",
                ew.first, ew.last, ew.samples, ew.rises, ew.worst_raw_rise, ew.worst_rise_with_tangential);
  return buf;
}

EnergyWatch watch_energy(Simulation& sim, long steps, long every) {
  const Scene& sc = sim.scene();
  const double m_min = 0.5 * mass_of(sc.grains.diameter_min);
  const double w = std::sqrt(sc.contact.k_n / m_min), c = 0.25 * std::pow(w * sc.integration.dt, 2);
  EnergyWatch ew;
  Energy e0 = energy(sim);
  ew.first = e0.total();
  double scale = 0;
  for (double m : {e0.kinetic, e0.potential, e0.elastic}) scale += std::abs(m);
  for (long done = 0; done < steps; done += every) {
    sim.step(every);
    ew.worst_overlap = std::max(ew.worst_overlap, sim.max_overlap());
    const Energy e1 = energy(sim);
    const double rise = e1.total() - e0.total(), allowed = c * (e0.elastic + e1.elastic) + 1e-9 * scale;
    if (rise > allowed) ++ew.rises;
    ++ew.samples;
    ew.worst_rise = std::max(ew.worst_rise, rise - allowed);
    ew.worst_raw_rise = std::max(ew.worst_raw_rise, rise);
    ew.worst_rise_with_tangential = std::max(ew.worst_rise_with_tangential, rise + e1.tangential - e0.tangential);
    e0 = e1;
  }
  ew.last = e0.total();
  return ew;
}

// --- A grain wedged between the front wall and the obstacle's bumps ---------------------------------

// A short stack of grains dropped onto the top of a bumpy obstacle, pushed against the front wall
// (z velocity -2) so that the lowest is wedged between the wall and the bumps of the outer layers,
// under the weight of the others. Smooth and rough front wall.
void wedge(const std::string& front_mu) {
  Simulation sim(make_scene({{"front", front_mu}, {"count", "4"}}, obstacle_block(3.0, 2.0)));
  const double top = 2.0 + 3.0;  // the obstacle's highest point (h_o + d_o)
  std::vector<GrainInit> g;
  const std::vector<double> d = {0.9, 1.1, 1.0, 1.1};
  double y = top + 0.02;
  for (size_t i = 0; i < d.size(); ++i) {
    y += 0.5 * d[i];
    g.push_back({{0.05 * (i % 2 ? 1 : -1), y, 0.5 * d[i] + 0.01}, {0.1, -1, -2}, Vec3::Zero(), d[i]});
    y += 0.5 * d[i] + 0.02;
  }
  sim.set_grains(grains(g));
  const auto ew = watch_energy(sim, 30000, 100);  // 3 time units
  const auto s = sim.grains_by_id();
  const auto& b = sim.obstacle_grains();
  const double envelope = 1.5;  // the obstacle's outer radius d_o / 2
  double closest = 1e9;
  for (size_t i = 0; i < s.position.size(); ++i)
    closest = std::min(closest, std::hypot(s.position[i].x(), s.position[i].y() - 3.5) - 0.5 * s.diameter[i]);
  std::printf("[measured] wedge (front mu %s): %zu bumps, max overlap %.3g (bound %.2g), %s, final kinetic energy %.3g, "
              "contacts %ld, closest grain surface %.4f from the axis (envelope %.2f)\n",
              front_mu.c_str(), b.size(), ew.worst_overlap, bound, describe(ew).c_str(), sim.kinetic_energy(),
              sim.contact_count(), closest, envelope);
  EXPECT_LT(ew.worst_overlap, 0.01);  // a gentle load: far below the bound
  EXPECT_EQ(ew.rises, 0);
  EXPECT_LT(ew.last, ew.first);
  EXPECT_GT(closest, envelope - 0.05);  // no grain pushed into the obstacle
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
    std::printf("[measured] 50 sqrt(gd) %s: max overlap %.5f (analytic peak %.5f, bound %.2f), closest approach to the "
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
    std::printf("[measured] 50 sqrt(gd) into the obstacle at z = %.2f: max overlap %.5f (single-bump peak %.5f), closest "
                "centre %.4f from the axis (envelope + R = %.2f), energy %.4f -> %.4f, v after (%.3f, %.3f, %.3f)\n",
                z, r.worst_overlap, peak, closest, envelope + R, r.before.total(), r.after.total(), va.x(), va.y(), va.z());
    EXPECT_LT(r.worst_overlap, bound);
    EXPECT_GT(closest, envelope);  // the centre never inside the obstacle's envelope
    EXPECT_LT(va.x(), 0);           // bounced back
    EXPECT_LT(r.after.total(), r.before.total());
    expect_inside(sim, "obstacle impact");
  }
}

// The smallest and largest grains head-on at 50 sqrt(g d) relative: the lightest pair of unequal
// grains, m_e = m(0.9) m(1.1) / (m(0.9) + m(1.1)).
TEST(HighSpeed, SmallestIntoLargest) {
  Simulation sim(make_scene({{"gravity", "0"}}));
  const double m1 = mass_of(0.9), m2 = mass_of(1.1), m_e = m1 * m2 / (m1 + m2), peak = peak_overlap(50, m_e);
  sim.set_grains(grains({{{-0.51, 10, 0.6}, {25, 0, 0}, Vec3::Zero(), 0.9}, {{0.51, 10, 0.6}, {-25, 0, 0}, Vec3::Zero(), 1.1}}));
  const Energy e0 = energy(sim);
  double worst = 0;
  for (int s = 0; s < 120; ++s) {
    sim.step(1);
    worst = std::max(worst, sim.max_overlap());
  }
  const Energy e1 = energy(sim);
  const auto g = sim.grains_by_id();
  std::printf("[measured] 0.9 into 1.1 at 50: max overlap %.5f (analytic %.5f), energy %.4f -> %.4f, momentum %.3g\n", worst,
              peak, e0.total(), e1.total(), m1 * g.velocity[0].x() + m2 * g.velocity[1].x() - (25 * m1 - 25 * m2));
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
      {"pair", "", {{{-1.0, 10, 0.6}, {100, 0, 0}, Vec3::Zero(), 1.1}, {{1.0, 10, 0.6}, {-100, 0, 0}, Vec3::Zero(), 1.1}},
       {"grain 0", "grain 1"}},
      {"obstacle", obstacle_block(3.0, 2.0), {{{-2.2, 3.5, 0.6}, {140, 0, 0}, Vec3::Zero(), 1.1}}, {"grain 0", "obstacle bump"}},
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
      g.push_back({{-4.375 + 1.25 * col, 0.7 + 1.25 * row, 0.6 + 0.04 * u(rng)}, {0.5 * u(rng), 0.5 * u(rng), 0.2 * u(rng)},
                   Vec3::Zero(), d});
    }
  sim.set_grains(grains(g));
  const double mass0 = total_mass(sim);
  const auto ew = watch_energy(sim, 80000, 200);  // 8 time units
  // The heaviest static load: at most the weight of everything on one contact (a loose upper bound).
  const double static_bound = mass0 / kn;
  std::printf("[measured] 0.9/1.1 pack of %zu: max overlap %.3g while settling, %.3g at rest (total weight / k_n = %.3g), "
              "%s, final kinetic energy per grain %.3g, contacts %ld\n",
              g.size(), ew.worst_overlap, sim.max_overlap(), static_bound, describe(ew).c_str(),
              sim.kinetic_energy() / g.size(), sim.contact_count());
  EXPECT_LT(ew.worst_overlap, bound);
  EXPECT_EQ(ew.rises, 0);
  EXPECT_LT(sim.max_overlap(), static_bound);  // settled: no overlap beyond the static load
  EXPECT_LT(sim.kinetic_energy() / g.size(), 1e-3);  // from ~0.1 per grain (thrown and falling)
  EXPECT_EQ(sim.grain_count(), g.size());
  EXPECT_DOUBLE_EQ(total_mass(sim), mass0);
  expect_inside(sim, "0.9/1.1 pack");
  for (const auto& x : sim.grains_by_id().position) EXPECT_GT(x.y(), 0.4) << "a grain below the closed base";
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() /
           ("silo-stab-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

// A tall narrow column filled and settled by the fill stage (run_fill), then left under its own weight:
// the overlap stays within the bound and the static load, and nothing creeps.
TEST(Packing, TallSettledColumnDoesNotCreep) {
  TempDir dir;
  std::string t = base_scene_text();
  t = with(t, "count", "120");
  t = with(t, "width", "4");
  t = with(t, "aperture", "2");
  t = with(t, "top_y", "50");
  const Scene sc = scene_from(t);
  const FillReport rep = run_fill(sc, dir / "fill.h5");
  const State st = read_state(dir / "fill.h5");
  Simulation sim = resume(sc, st, dir / "fill.h5");
  const double weight = total_mass(sim) * sc.gravity;
  std::printf("[measured] fill of %ld grains in W = 4: height %.2f, max overlap %.3g, %.1f time units\n", rep.grains,
              rep.fill_height, rep.max_overlap, rep.simulated_time);
  EXPECT_GT(rep.fill_height, 25);  // a tall column: ~ 30 d for a width of 4 d
  EXPECT_LT(rep.max_overlap, bound);
  // Let it rest, then watch it for 5 time units.
  sim.step(10000);
  const auto a = sim.grains_by_id();
  const auto ew = watch_energy(sim, 50000, 500);
  const auto b = sim.grains_by_id();
  double creep = 0, speed = 0;
  for (size_t i = 0; i < a.position.size(); ++i) {
    creep = std::max(creep, (b.position[i] - a.position[i]).norm());
    speed = std::max(speed, b.velocity[i].norm());
  }
  std::printf("[measured] column at rest: max overlap %.3g (total weight / k_n = %.3g), largest displacement over 5 time units "
              "%.3g, largest speed %.3g, %s\n",
              sim.max_overlap(), weight / kn, creep, speed, describe(ew).c_str());
  EXPECT_LT(ew.worst_overlap, weight / kn);
  EXPECT_LT(creep, 1e-4);
  EXPECT_EQ(ew.rises, 0);
  expect_inside(sim, "column");
}

// --- A long recirculating run ------------------------------------------------------------------

// A small silo (W = 10, D = 5) discharging through its aperture and recirculating for 15 time units
// (30 to 160 crossings of the outlet): no grain lost or escaped through a wall, count and
// mass constant, every value finite, the overlap bounded.
void recirculate(const std::string& walls_mu, bool obstacle) {
  std::string t = base_scene_text();
  t = with(t, "front", walls_mu);
  t = with(t, "rear", walls_mu);
  t = with(t, "aperture", "5");
  t = with(t, "top_y", "16");
  const Scene sc = scene_from(t + (obstacle ? obstacle_block(2.0, 2.0) : ""));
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
  for (int chunk = 0; chunk < 75; ++chunk) {
    sim.step(2000);
    worst = std::max(worst, sim.max_overlap());
    ASSERT_EQ(sim.grain_count(), g.size());
    expect_inside(sim, "recirculation");
    if (::testing::Test::HasFailure()) return;
  }
  std::printf("[measured] recirculation (walls mu %s, obstacle %d): %zu grains, %lld crossings of the outlet in %.0f time units, "
              "max overlap %.3g, mass %.12f -> %.12f\n",
              walls_mu.c_str(), obstacle, g.size(), (long long)sim.outflow_count(), sim.time(), worst, mass0, total_mass(sim));
  // It flowed and recirculated: a grain that crossed the outlet fell to exit_y and re-entered at the top
  // (with the obstacle it flows at ~5 grains per time unit, without at ~11).
  EXPECT_GE(sim.outflow_count(), (long)g.size() / 2);
  EXPECT_LT(worst, bound);
  EXPECT_DOUBLE_EQ(total_mass(sim), mass0);
}

TEST(LongRun, RecirculatingSmoothWallsWithObstacle) { recirculate("0.0", true); }
TEST(LongRun, RecirculatingRoughWalls) { recirculate("0.4", false); }

// A closed dissipative box (outlet closed): grains thrown about with friction everywhere; the total
// mechanical energy, sampled every 0.01 time units for 5 time units, never rises.
TEST(LongRun, ClosedBoxEnergyNeverRises) {
  Simulation sim(make_scene({{"front", "0.4"}, {"rear", "0.4"}}, obstacle_block(2.0, 3.0)));
  sim.set_outlet_open(false);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<GrainInit> g;
  for (int row = 0; row < 6; ++row)
    for (int col = 0; col < 8; ++col) {
      const double y = 0.7 + 1.25 * row + (row >= 2 ? 4.0 : 0.0);  // rows 2.. above the obstacle (y 3..5)
      g.push_back({{-4.375 + 1.25 * col, y, 0.6 + 0.04 * u(rng)}, {2 * u(rng), 2 * u(rng), 0.5 * u(rng)},
                   {3 * u(rng), 3 * u(rng), 3 * u(rng)}, 1.0 + 0.1 * u(rng)});
    }
  sim.set_grains(grains(g));
  const double mass0 = total_mass(sim);
  const auto ew = watch_energy(sim, 50000, 100);
  std::printf("[measured] closed box, %zu grains: %s, max overlap %.3g\n", g.size(), describe(ew).c_str(), ew.worst_overlap);
  EXPECT_EQ(ew.rises, 0);
  EXPECT_LT(ew.last, ew.first);
  EXPECT_LT(ew.worst_overlap, bound);
  EXPECT_EQ(sim.outflow_count(), 0);
  EXPECT_DOUBLE_EQ(total_mass(sim), mass0);
  expect_inside(sim, "closed box");
}

}  // namespace
