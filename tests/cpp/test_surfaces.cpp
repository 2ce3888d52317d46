// Surfaces with their own laws (scene format 2), the legacy walls: section, the contact law's own
// collision time where the scene takes it from, and the state file's surface histories and obstacle.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <ostream>
#include <random>
#include <string>

#include "fixture.hpp"
#include "io/h5.hpp"
#include "geometry/obstacle.hpp"
#include "io/state_io.hpp"

using namespace silo;
using namespace silo::test;

namespace {

// The fixture's surfaces (front 0, rear 0, left 0.4, right 0.4, base 0.4) written as format 1 (walls:).
std::string format1_text() {
  std::string t = base_scene_text();
  const size_t a = t.find("surfaces:\n"), b = t.find("contact:\n");
  return t.substr(0, a) + "walls:\n  front: 0.0\n  rear: 0.0\n  side: 0.4\n  base: 0.4\n" + t.substr(b);
}
std::string format2_text() { return base_scene_text(); }

double mass_of(double d) { return M_PI / 6 * d * d * d; }

}  // namespace

TEST(Surfaces, LegacyWallsAreTheSameSceneAsFormat2) {
  const Scene legacy = scene_from(format1_text()), v2 = scene_from(format2_text());
  ASSERT_EQ(legacy.surfaces.size(), 5u);
  ASSERT_EQ(v2.surfaces.size(), 5u);
  for (size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(legacy.surfaces[k].name, surface_names[k]);
    EXPECT_EQ(v2.surfaces[k].name, surface_names[k]);
    EXPECT_TRUE(legacy.surfaces[k].law == v2.surfaces[k].law) << surface_names[k];
  }
  EXPECT_EQ(v2.surface("left").law.get("mu"), 0.4);
  EXPECT_EQ(v2.surface("front").law.get("mu"), 0.0);
  EXPECT_EQ(v2.surface("front").law.get("k_n"), 1e6);  // the grains' law where the surface says nothing
  EXPECT_EQ(legacy.physics_difference(v2, true), "");
  // And the same motion, bit for bit: a grain sliding along the base into the side wall.
  auto run = [](const Scene& sc) {
    Simulation sim(sc);
    sim.set_grains(grains({{{4.0, 0.45, 0.6}, {2, -0.5, 0.3}, {0, 0, 1}, 1.0}}));
    sim.step(3000);
    return sim.grains_by_id();
  };
  const auto a = run(legacy), b = run(v2);
  EXPECT_EQ(a.position[0], b.position[0]);
  EXPECT_EQ(a.omega[0], b.omega[0]);
}

TEST(Surfaces, RefusalsNameTheKey) {
  const std::string both = format2_text() + "walls:\n  front: 0\n  rear: 0\n  side: 0.4\n  base: 0.4\n";
  EXPECT_NE(parse_error(both).find("walls: give surfaces: (scene format 2) or walls: (format 1), not both"), std::string::npos)
      << parse_error(both);
  std::string no_right = format2_text();
  no_right.erase(no_right.find("  right: {mu: 0.4}\n"), std::string("  right: {mu: 0.4}\n").size());
  EXPECT_NE(parse_error(no_right).find("surfaces.right: missing key"), std::string::npos) << parse_error(no_right);
  std::string top = format2_text();
  top.insert(top.find("contact:\n"), "  top: {mu: 0.4}\n");
  EXPECT_NE(parse_error(top).find("surfaces.top: unknown key"), std::string::npos) << parse_error(top);
  const std::string no_mu = with_surface(format2_text(), "base", "k_n: 2.0e6");
  EXPECT_NE(parse_error(no_mu).find("surfaces.base.mu: missing key"), std::string::npos) << parse_error(no_mu);
  EXPECT_NE(parse_error(with_surface(format2_text(), "front", "mu: 0.0, k_n: 0")).find("surfaces.front.k_n: expected a positive number"),
            std::string::npos);
  EXPECT_NE(parse_error(with_surface(format2_text(), "front", "mu: 0.0, stiffness: 3")).find("surfaces.front.stiffness: unknown key"),
            std::string::npos);
  const std::string law = with(base_scene_text(), "k_n", "1.0e6\n  law: hertz_mindlin");
  EXPECT_NE(parse_error(law).find("contact.law: expected one of " + law_names() + ", got 'hertz_mindlin'"), std::string::npos)
      << parse_error(law);
}

TEST(Surfaces, TheTimeStepRefusalNamesTheStiffestSurface) {
  const std::string stiff_base = with_surface(format2_text(), "base", "mu: 0.4, k_n: 1.0e9");
  const std::string e = parse_error(stiff_base);
  ASSERT_EQ(e, "");  // parsing does not check dt; a simulation does
  const Scene sc = scene_from(stiff_base);
  EXPECT_EQ(sc.stiffest_collision().between, "grain-base");
  // t_c = pi / sqrt(k_n / m - gamma_n^2 / 4) for the smallest grain against the base.
  const double m = mass_of(0.9), tc = M_PI / std::sqrt(1e9 / m - 1e4);
  EXPECT_NEAR(sc.stiffest_collision_time(), tc, 1e-12 * tc);
  try {
    Simulation sim(sc);
    FAIL() << "accepted a time step of 1e-4 for t_c = " << tc;
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("grain-base"), std::string::npos) << err.what();
  }
}

TEST(Surfaces, OnlyFrictionalSurfacesKeepHistories) {
  Simulation sim(scene_from(format2_text()));
  // Resting on the closed base (overlap m g / k_n), sliding towards the right wall.
  sim.set_grains(grains({{{3.0, 0.5 - 5e-7, 0.55}, {0.5, 0, 0}, Vec3::Zero(), 1.0}}));
  sim.step(200);
  const auto h = sim.surface_histories();
  EXPECT_EQ(h.count("front"), 0u);
  EXPECT_EQ(h.count("rear"), 0u);
  for (const char* name : {"left", "right", "base"}) ASSERT_EQ(h.count(name), 1u) << name;
  // Pressed on the base and sliding, the grain has a history there; it never reached the left wall.
  EXPECT_GT(h.at("base")[0].norm(), 0);
  EXPECT_EQ(h.at("left")[0].norm(), 0);
}

namespace {

struct TempFile {
  std::string path;
  TempFile() {
    char name[] = "/tmp/silo-test-surfaces-XXXXXX.h5";
    const int fd = mkstemps(name, 3);
    close(fd);
    path = name;
  }
  ~TempFile() { std::remove(path.c_str()); }
};

// A state with an obstacle and histories against the base and the side wall.
Simulation state_scene() {
  Simulation sim(scene_from(with(format2_text(), "count", "3") + obstacle_block(3, 2)));
  // Two grains sliding on the closed base, one resting off-centre on the obstacle's top bumps (4 layers
  // at z = 0.15 .. 1.05, the top bump's centre at y = 3.5 + 1.35).
  sim.set_grains(grains({{{3.0, 0.5 - 5e-7, 0.55}, {0.5, 0, 0}, Vec3::Zero(), 1.0},
                         {{-3.0, 0.5 - 5e-7, 0.6}, {-0.3, 0, 0}, Vec3::Zero(), 1.0},
                         {{0.1, 4.85 + std::sqrt(0.65 * 0.65 - 0.1 * 0.1 - 0.15 * 0.15) - 1e-6, 0.6}, Vec3::Zero(), Vec3::Zero(), 1.0}}));
  sim.step(300);
  return sim;
}

}  // namespace

TEST(Surfaces, StateFilesKeepHistoriesByNameAndTheObstacleOutline) {
  const Simulation sim = state_scene();
  EXPECT_GT(sim.surface_histories().at("base")[0].norm(), 0);
  EXPECT_GT(sim.pair_histories().size(), 0u);  // the rising grain against the bumps
  TempFile f;
  write_state(f.path, sim, "sample", Rng(3));
  const State st = read_state(f.path);
  EXPECT_EQ(st.surface_shear, sim.surface_histories());
  hid_t file = H5Fopen(f.path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GT(H5Lexists(file, "surfaces", H5P_DEFAULT), 0);
  H5Fclose(file);
  const auto bumps = h5::read_doubles(h5::open_file(f.path), "obstacle/position");
  EXPECT_EQ(bumps, sim.obstacle_grains().pos.v);
  EXPECT_EQ(bumps, make_obstacle(*sim.scene().obstacle, sim.scene().silo.thickness).pos.v);
}

TEST(Surfaces, AStateWhoseObstacleIsNotThisSolversIsRefused) {
  const Simulation sim = state_scene();
  TempFile f;
  write_state(f.path, sim, "sample", Rng(3));
  {
    // Move one bump by 1e-6 d, as another layout would (1e-9 d is what another libm may differ by).
    hid_t file = H5Fopen(f.path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t ds = H5Dopen2(file, "obstacle/position", H5P_DEFAULT);
    std::vector<double> p = sim.obstacle_grains().pos.v;
    p[0] += 1e-6;
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
    H5Dclose(ds);
    H5Fclose(file);
  }
  try {
    read_state(f.path);
    FAIL() << "a moved bump was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle/position"), std::string::npos) << e.what();
  }
}

// Version 1 files (walls/side_left/shear, ...) are still read, into the new names.
TEST(Surfaces, Version1StatesAreRead) {
  const Simulation sim = state_scene();
  TempFile f;
  write_state(f.path, sim, "sample", Rng(3));
  {
    hid_t file = H5Fopen(f.path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Gclose(H5Gcreate2(file, "walls", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    const std::pair<const char*, const char*> names[] = {{"left", "side_left"}, {"right", "side_right"}, {"base", "base"}};
    for (const auto& [now, then] : names) {
      H5Gclose(H5Gcreate2(file, (std::string("walls/") + then).c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      ASSERT_GE(H5Lmove(file, (std::string("surfaces/") + now + "/shear").c_str(), file,
                        (std::string("walls/") + then + "/shear").c_str(), H5P_DEFAULT, H5P_DEFAULT),
                0);
    }
    H5Ldelete(file, "surfaces", H5P_DEFAULT);
    H5Ldelete(file, "obstacle", H5P_DEFAULT);  // version 1 did not store it
    H5Adelete(file, "attribute_checksum");     // nor a checksum of its attributes
    hid_t a = H5Aopen(file, "format_version", H5P_DEFAULT);
    const int64_t one = 1;
    H5Awrite(a, H5T_NATIVE_INT64, &one);
    H5Aclose(a);
    H5Fclose(file);
  }
  const State st = read_state(f.path);
  EXPECT_EQ(st.surface_shear, sim.surface_histories());
  EXPECT_GT(st.surface_shear.at("base")[0].norm(), 0);
}

// The silo's walls as the compiler knows them (AxisPlane) and as any plane (Plane) give the same
// contact, bit for bit, at random points near each: beside and inside the aperture, above and
// below the base, open and closed.
TEST(Surfaces, CoordinatePlanesAreTheGenericPlaneBitForBit) {
  const Scene sc = scene_from(format2_text());
  const std::vector<Surface> s = silo_surfaces(sc);
  ASSERT_TRUE((are_kinds<SiloWalls>(s, std::make_index_sequence<5>{})));
  const SiloWalls kinds = kinds_of<SiloWalls>(s, std::make_index_sequence<5>{});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  long touching = 0, rims = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // Near a wall: x across the width (and past the aperture's rims), y around the base, z across the thickness.
    const Vec3 x(6 * u(rng), 0.6 * u(rng), 0.6 + 0.7 * u(rng));
    const double R = 0.45 + 0.1 * (u(rng) + 1) / 2;
    const bool open = trial % 2;
    auto same = [&](const auto& kind, const Plane& p, const char* name) {
      SurfaceContact a{}, b{};
      const bool ta = kind.contact(x, R, open, a), tb = p.contact(x, R, open, b);
      ASSERT_EQ(ta, tb) << name << " at " << x.transpose();
      if (!ta) return;
      ++touching;
      EXPECT_EQ(a.overlap, b.overlap) << name;
      for (int c = 0; c < 3; ++c) EXPECT_EQ(std::signbit(a.normal[c]), std::signbit(b.normal[c])) << name;
      EXPECT_EQ(a.normal, b.normal) << name;
      if (std::string(name) == "base" && open && std::abs(x.x()) < 2) ++rims;
    };
    same(std::get<0>(kinds), s[0].shape, "front");
    same(std::get<1>(kinds), s[1].shape, "rear");
    same(std::get<2>(kinds), s[2].shape, "left");
    same(std::get<3>(kinds), s[3].shape, "right");
    same(std::get<4>(kinds), s[4].shape, "base");
  }
  EXPECT_GT(touching, 10000);
  EXPECT_GT(rims, 100);  // the aperture's rims were reached
}

// The per-grain pass with the walls folded in, and one generic pass per surface: the same run, bit
// for bit (the generic path is what any surface beyond the silo's five takes).
TEST(Surfaces, FoldedAndSeparateSurfacePassesAgreeBitForBit) {
  auto run = [](bool fold) {
    set_fold_silo_walls(fold);
    // A frictional front wall too, so that every kind of surface term runs.
    const std::string text = with_mu(with(format2_text(), "count", "3"), "front", "0.3");
    Simulation sim(scene_from(text + obstacle_block(3, 2)));
    sim.set_outlet_open(true);
    sim.set_grains(grains({{{3.0, 0.5 - 5e-7, 0.55}, {0.5, 0, -0.2}, Vec3::Zero(), 1.0},
                           {{-4.4, 0.7, 0.6}, {-0.3, 0, -0.4}, {0, 1, 0}, 1.0},
                           {{0.1, 4.85 + std::sqrt(0.65 * 0.65 - 0.1 * 0.1 - 0.15 * 0.15) - 1e-6, 0.6}, Vec3::Zero(), Vec3::Zero(), 1.0}}));
    sim.step(600);  // while the first grain still slides on the base (a stored history)
    set_fold_silo_walls(true);
    return std::make_pair(sim.grains_by_id(), sim.surface_histories());
  };
  const auto folded = run(true), separate = run(false);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(folded.first.position[i], separate.first.position[i]) << i;
    EXPECT_EQ(folded.first.velocity[i], separate.first.velocity[i]) << i;
    EXPECT_EQ(folded.first.omega[i], separate.first.omega[i]) << i;
  }
  EXPECT_EQ(folded.second, separate.second);
  // The run touched frictional surfaces: histories that are not all zero.
  double stored = 0;
  for (const auto& [name, shear] : folded.second)
    for (const Vec3& h : shear) stored += h.norm();
  EXPECT_GT(stored, 0);
}

// The folded visit runs a block of 64 grains at a time (forces.cpp): with many grains, several blocks,
// some touching the front wall, some the rear, some neither, the run is bit for bit the generic passes',
// contacts counted alike.
TEST(Surfaces, FoldedVisitInBlocksAgreesBitForBitWithTheGenericPasses) {
  std::vector<GrainInit> list;
  for (int j = 0; j < 30; ++j)
    for (int i = 0; i < 9; ++i) {
      const double d = 0.9 + 0.02 * ((7 * i + 3 * j) % 11);
      const double R = 0.5 * d, z = std::vector<double>{R - 0.02, 0.6, 1.2 - R + 0.02}[(i + 2 * j) % 3];  // front, neither, rear
      list.push_back({{-4.5 + 1.12 * i, 0.6 + 1.12 * j, z}, {0.1 * ((i % 3) - 1), 0, 0.3 * (((i + j) % 5) - 2)},
                      {0, 0.5 * ((j % 3) - 1), 0}, d});
    }
  ASSERT_GT(list.size(), 4u * 64u);
  auto run = [&](bool fold) {
    set_fold_silo_walls(fold);
    Simulation sim(scene_from(with(format2_text(), "count", std::to_string(list.size()))));
    sim.set_outlet_open(true);
    sim.set_grains(grains(list));
    long contacts = 0;
    for (int s = 0; s < 300; ++s) sim.step(), contacts += sim.contact_count();
    set_fold_silo_walls(true);
    return std::make_pair(sim.grains_by_id(), contacts);
  };
  const auto folded = run(true), separate = run(false);
  EXPECT_EQ(folded.second, separate.second);
  EXPECT_GT(folded.second, 300L * 20);  // the walls touched throughout (about 40 contacts a step)
  for (size_t i = 0; i < list.size(); ++i) {
    EXPECT_EQ(folded.first.position[i], separate.first.position[i]) << i;
    EXPECT_EQ(folded.first.velocity[i], separate.first.velocity[i]) << i;
    EXPECT_EQ(folded.first.omega[i], separate.first.omega[i]) << i;
    EXPECT_EQ(folded.first.force[i], separate.first.force[i]) << i;
  }
}

// The folded visit skips the left and right walls and the base for a grain that cannot reach them before
// the next rebuild (forces.cpp: find_near_walls). Grains thrown at them from two grains away cross that
// boundary between rebuilds: each still bounces off its wall, and the run is bit for bit the generic
// passes', which test every surface for every grain at every step.
TEST(Surfaces, GrainsThrownAtTheSideWallsAndBaseFromAfarBounceAsTheGenericPassesSay) {
  auto run = [](bool fold) {
    set_fold_silo_walls(fold);
    Simulation sim(scene_from(with(format2_text(), "count", "3")));
    sim.set_outlet_open(true);
    sim.set_grains(grains({{{-3.0, 3.0, 0.6}, {-5, 0, 0}, Vec3::Zero(), 1.0},    // at the left wall (x = -5)
                           {{3.2, 6.0, 0.6}, {4, 0, 0}, {0, 0, 2}, 1.0},         // the right wall (x = 5)
                           {{3.5, 2.0, 0.6}, {0.5, -6, 0}, Vec3::Zero(), 1.0}}));  // the base beside the aperture
    sim.step(5000);
    set_fold_silo_walls(true);
    return std::make_tuple(sim.grains_by_id(), sim.surface_histories(), sim.neighbour_rebuilds());
  };
  const auto [folded, folded_shear, rebuilds] = run(true);
  const auto [separate, separate_shear, separate_rebuilds] = run(false);
  EXPECT_GT(rebuilds, 20);  // the approach spans many rebuilds (a rebuild every 0.1 d travelled)
  EXPECT_EQ(rebuilds, separate_rebuilds);
  EXPECT_GT(folded.velocity[0].x(), 0);   // bounced off the left wall
  EXPECT_LT(folded.velocity[1].x(), 0);   // and the right one
  EXPECT_GT(folded.velocity[2].y(), -1);  // stopped or bounced by the base (it fell at 6 d per time unit)
  EXPECT_GT(folded.position[0].x(), -5 + 0.4);  // none went through its wall
  EXPECT_LT(folded.position[1].x(), 5 - 0.4);
  EXPECT_GT(folded.position[2].y(), 0.4);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(folded.position[i], separate.position[i]) << i;
    EXPECT_EQ(folded.velocity[i], separate.velocity[i]) << i;
    EXPECT_EQ(folded.omega[i], separate.omega[i]) << i;
  }
  EXPECT_EQ(folded_shear, separate_shear);
}

// Where the fill places grains and what a state's positions are checked against: between the side
// walls across x and between the front and rear walls across z, as the surfaces put them; the base,
// open through its aperture, bounds nothing.
TEST(Surfaces, TheWallSpanIsWhereTheSurfacesAre) {
  const Scene sc = scene_from(format2_text());
  const WallSpan w = wall_span(silo_surfaces(sc));
  EXPECT_EQ(w.lo[0], -0.5 * sc.silo.width);
  EXPECT_EQ(w.hi[0], 0.5 * sc.silo.width);
  EXPECT_EQ(w.lo[2], 0.0);
  EXPECT_EQ(w.hi[2], sc.silo.thickness);
  EXPECT_EQ(w.lo[1], -INFINITY);
  EXPECT_EQ(w.hi[1], INFINITY);
}

// --- every surface kind x law, one table (issue 22, item 4) ----------------------------------------
// A row is a surface and the law it has there (its surfaces: entry); a new law or a new surface is one
// row. Each is checked against the law's own numbers for a grain against a fixed body (m_e = m):
// - the head-on bounce's collision time and restitution, to 1 % (dt = 1e-6 resolves t_c ~ 1.6e-3 to
//   0.1 %; the velocity-Verlet lag of the dashpot is ~ gamma_n dt = 2e-4), with no tangential motion
//   or spin made, and the same t_c as the scene reports (silo check, the time-step refusal); where the
//   row's law is not the grains', the grains' law would give other numbers (the test tells them apart);
// - an oblique bounce (v_t = 5 v_n: gross sliding throughout, tan(theta) above 7 mu (1 + e) / 2):
//   |F_t| <= mu |F_n| at every step, and reached; a history kept while in contact;
// - with mu = 0, the normal-only path: no tangential force at any step, the tangential velocity and the
//   spin kept bit for bit, no history.

namespace {

struct SurfaceKind {
  const char* name;
  Vec3 normal;  // into the silo
  Vec3 point;   // on the surface, clear of the others (W = 10, t = 1.2, D = 4)
  Vec3 tangent;
};
const SurfaceKind surface_kinds[] = {
    {"front", {0, 0, 1}, {0, 10, 0}, {0, 1, 0}},   {"rear", {0, 0, -1}, {0, 10, 1.2}, {0, 1, 0}},
    {"left", {1, 0, 0}, {-5, 10, 0.6}, {0, 1, 0}}, {"right", {-1, 0, 0}, {5, 10, 0.6}, {0, 1, 0}},
    {"base", {0, 1, 0}, {3.5, 0, 0.6}, {1, 0, 0}},  // beside the aperture (|x| < 2)
};

struct LawRow {
  const char* name;
  const char* keys;  // the surface's entry, as in a scene
};
const LawRow law_rows[] = {
    {"GrainsLawRough", "mu: 0.4"},
    {"GrainsLawFrictionless", "mu: 0.0"},
    {"OwnStiffness", "mu: 0.4, k_n: 4.0e6"},
    {"OwnStiffnessFrictionless", "mu: 0.0, k_n: 4.0e6"},
    {"OwnDampingAndTangentialLaw", "mu: 0.25, gamma_n: 50, k_t: 1.0e5, gamma_t: 80"},
};

// Test names and failure messages show the row, not its bytes.
void PrintTo(const SurfaceKind& k, std::ostream* os) { *os << k.name; }
void PrintTo(const LawRow& r, std::ostream* os) { *os << r.name << " {" << r.keys << "}"; }

class SurfaceLaw : public ::testing::TestWithParam<std::tuple<SurfaceKind, LawRow>> {
 protected:
  const SurfaceKind& kind() const { return std::get<0>(GetParam()); }
  Scene scene() const {
    return scene_from(with(with(with_surface(base_scene_text(), kind().name, std::get<1>(GetParam()).keys), "gravity", "0"),
                           "dt", "1.0e-6"));
  }
  // A grain of d = 1 just off the surface, moving at `v`; steps until its contact is over, calling
  // `each` after every step in contact.
  template <class Each>
  void bounce(Simulation& sim, const Vec3& v, Each each, long& in_contact) const {
    const double R = 0.5;
    sim.set_outlet_open(true);  // the base beside the aperture is a plane either way
    sim.set_grains(grains({{kind().point + (R + 5e-4) * kind().normal, v, Vec3::Zero(), 1.0}}));
    bool started = false;
    in_contact = 0;
    for (long s = 0; s < 100000; ++s) {
      sim.step(1);
      if (sim.contact_count() > 0) {
        started = true, ++in_contact;
        each(sim);
      } else if (started) {
        return;
      }
    }
    ADD_FAILURE() << "no complete contact";
  }
};

std::string row_name(const ::testing::TestParamInfo<std::tuple<SurfaceKind, LawRow>>& info) {
  std::string s = std::get<0>(info.param).name;
  s[0] = (char)std::toupper(s[0]);
  return s + std::get<1>(info.param).name;
}

}  // namespace

TEST_P(SurfaceLaw, HeadOnBounceHasTheLawsCollisionTimeAndRestitution) {
  const Scene sc = scene();
  const LawSpec& law = sc.surface(kind().name).law;
  Simulation sim(sc);
  long steps = 0;
  bounce(sim, -kind().normal, [](Simulation&) {}, steps);
  const auto g = sim.grains_by_id();
  const double m = mass_of(1.0);
  const Impact wall{m, 0.5};  // a grain of d = 1 against a fixed surface
  const double tc = collision_time(law, wall), e = restitution(law, wall);
  const double measured_tc = steps * 1e-6, measured_e = g.velocity[0].dot(kind().normal);
  std::printf("[measured] %s (%s): t_c %.6e (law %.6e, %+.3f%%), e_n %.6f (law %.6f, %+.3f%%)\n", kind().name,
              std::get<1>(GetParam()).keys, measured_tc, tc, 100 * (measured_tc / tc - 1), measured_e, e,
              100 * (measured_e / e - 1));
  EXPECT_NEAR(measured_tc, tc, 0.01 * tc);
  EXPECT_NEAR(measured_e, e, 0.01 * e);
  EXPECT_LT((g.velocity[0] - measured_e * kind().normal).norm(), 1e-12) << "no tangential motion from a head-on bounce";
  EXPECT_LT(g.omega[0].norm(), 1e-12);
  for (const auto& i : sc.interactions(1.0))
    if (i.between == std::string("grain-") + kind().name) {
      EXPECT_DOUBLE_EQ(collision_time(*i.law, i.impact), tc);
    }
  if (law.get("k_n") != sc.contact.get("k_n") || law.get("gamma_n") != sc.contact.get("gamma_n")) {
    const double tc_g = collision_time(sc.contact, wall), e_g = restitution(sc.contact, wall);
    EXPECT_GT(std::max(std::abs(tc_g / tc - 1), std::abs(e_g / e - 1)), 0.05) << "the grains' law would pass too";
  }
}

TEST_P(SurfaceLaw, ObliqueBounceRespectsTheCoulombBoundOrHasNoFriction) {
  const Scene sc = scene();
  const double mu = sc.surface(kind().name).law.get("mu");
  Simulation sim(sc);
  const Vec3 n = kind().normal;
  double worst = 0, reached = 0;
  long with_history = 0, steps = 0;
  bool exact_zero = true;
  bounce(sim, -n + 5 * kind().tangent, [&](Simulation& s) {
    const Vec3 f = s.grains_by_id().force[0];  // gravity 0: all of it is the surface's
    const double fn = f.dot(n), ft = (f - fn * n).norm();
    exact_zero = exact_zero && ft == 0;
    if (mu > 0) {
      worst = std::max(worst, ft - mu * std::abs(fn) * (1 + 1e-9));
      reached = std::max(reached, ft / (mu * std::abs(fn)));
    }
    const auto h = s.surface_histories();
    with_history += h.count(kind().name) && h.at(kind().name)[0].norm() > 0;
  }, steps);
  const auto g = sim.grains_by_id();
  if (mu > 0) {
    EXPECT_LE(worst, 1e-12) << "|F_t| above mu |F_n|";
    EXPECT_GT(reached, 0.999) << "the bound was reached (gross sliding)";
    EXPECT_GT(with_history, steps / 2) << "a history kept while in contact";
    EXPECT_LT(g.velocity[0].dot(kind().tangent), 5.0 - 1e-3) << "friction slowed the sliding";
  } else {
    EXPECT_TRUE(exact_zero) << "a tangential force on the normal-only path";
    EXPECT_EQ(g.velocity[0].dot(kind().tangent), 5.0);
    EXPECT_EQ(g.omega[0], Vec3::Zero());
    EXPECT_EQ(sim.surface_histories().count(kind().name), 0u) << "a frictionless surface keeps no history";
  }
}

INSTANTIATE_TEST_SUITE_P(EveryKindAndLaw, SurfaceLaw,
                         ::testing::Combine(::testing::ValuesIn(surface_kinds), ::testing::ValuesIn(law_rows)), row_name);
