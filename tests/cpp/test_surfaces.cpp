// Surfaces with their own laws (scene format 2), the legacy walls: section, the contact law's own
// collision time where the scene takes it from, and the state file's surface histories and obstacle.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <string>

#include "fixture.hpp"
#include "h5.hpp"
#include "obstacle.hpp"
#include "state_io.hpp"

using namespace silo;
using namespace silo::test;

namespace {

// The fixture's walls: section (front 0, rear 0, side 0.4, base 0.4) written as format 2, with
// `extra` lines added to one surface (e.g. {"front", "    k_n: 4.0e6\n"}).
std::string format2_text(const std::string& surface = "", const std::string& extra = "") {
  std::string t = base_scene_text();
  const size_t a = t.find("walls:\n"), b = t.find("contact:\n");
  std::string s = "surfaces:\n";
  const std::pair<const char*, const char*> mu[] = {{"front", "0.0"}, {"rear", "0.0"}, {"left", "0.4"}, {"right", "0.4"}, {"base", "0.4"}};
  for (const auto& [name, m] : mu) {
    s += std::string("  ") + name + ":\n    mu: " + m + "\n";
    if (surface == name) s += extra;
  }
  return t.substr(0, a) + s + t.substr(b);
}

double mass_of(double d) { return M_PI / 6 * d * d * d; }

}  // namespace

TEST(Surfaces, LegacyWallsAreTheSameSceneAsFormat2) {
  const Scene legacy = scene_from(base_scene_text()), v2 = scene_from(format2_text());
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
  no_right.erase(no_right.find("  right:\n"), std::string("  right:\n    mu: 0.4\n").size());
  EXPECT_NE(parse_error(no_right).find("surfaces.right: missing key"), std::string::npos) << parse_error(no_right);
  std::string top = format2_text();
  top.insert(top.find("contact:\n"), "  top:\n    mu: 0.4\n");
  EXPECT_NE(parse_error(top).find("surfaces.top: unknown key"), std::string::npos) << parse_error(top);
  std::string no_mu = format2_text();
  no_mu.replace(no_mu.find("  base:\n    mu: 0.4\n"), std::string("  base:\n    mu: 0.4\n").size(), "  base:\n    k_n: 2.0e6\n");
  EXPECT_NE(parse_error(no_mu).find("surfaces.base.mu: missing key"), std::string::npos) << parse_error(no_mu);
  EXPECT_NE(parse_error(format2_text("front", "    k_n: 0\n")).find("surfaces.front.k_n: expected a positive number"),
            std::string::npos);
  EXPECT_NE(parse_error(format2_text("front", "    stiffness: 3\n")).find("surfaces.front.stiffness: unknown key"),
            std::string::npos);
  const std::string law = with(base_scene_text(), "k_n", "1.0e6\n  law: hertz_mindlin");
  EXPECT_NE(parse_error(law).find("contact.law: expected one of linear_spring_dashpot, got 'hertz_mindlin'"), std::string::npos)
      << parse_error(law);
}

// A wall with its own stiffness: the bounce has that law's collision time and restitution (m_e = m),
// not the grains'.
TEST(Surfaces, AWallWithItsOwnStiffnessBouncesWithItsOwnLaw) {
  const double k_wall = 4e6, d = 1.0, m = mass_of(d), R = 0.5 * d;
  Scene sc = scene_from(with(with(format2_text("front", "    k_n: 4.0e6\n"), "gravity", "0"), "dt", "1.0e-6"));
  Simulation sim(sc);
  sim.set_grains(grains({{{0, 10, R + 5e-4}, {0, 0, -1}, Vec3::Zero(), d}}));
  struct {
    double tc, e;
  } b;
  {
    long in_contact = 0;
    bool started = false;
    for (long s = 0; s < 100000; ++s) {
      sim.step(1);
      if (sim.contact_count() > 0) started = true, ++in_contact;
      else if (started) break;
    }
    EXPECT_TRUE(started);
    b = {in_contact * 1e-6, sim.grains_by_id().velocity[0].z()};  // restitution: v_after / |v_before| = v_z / 1
  }
  const SpringDashpot wall{k_wall, 200, 2e6 / 7, 200, 0.0}, grains_law{1e6, 200, 2e6 / 7, 200, 0.0};
  const double tc = wall.collision_time(m), e = wall.restitution(m);
  std::printf("[measured] front wall k_n = 4e6: t_c %.6e (law %.6e, %+.3f%%), e_n %.6f (law %.6f, %+.3f%%)\n", b.tc, tc,
              100 * (b.tc / tc - 1), b.e, e, 100 * (b.e / e - 1));
  EXPECT_NEAR(b.tc, tc, 0.01 * tc);
  EXPECT_NEAR(b.e, e, 0.01 * e);
  // The grains' law would give a contact twice as long: the test tells the two apart.
  EXPECT_GT(grains_law.collision_time(m), 1.8 * tc);
  // The scene reports the same collision time (silo check, the time-step refusal).
  for (const auto& i : sc.interactions(d))
    if (i.between == "grain-front") {
      EXPECT_DOUBLE_EQ(collision_time(*i.law, i.m_e), tc);
    }
}

TEST(Surfaces, TheTimeStepRefusalNamesTheStiffestSurface) {
  const std::string e = parse_error(format2_text("base", "    k_n: 1.0e9\n"));
  ASSERT_EQ(e, "");  // parsing does not check dt; a simulation does
  const Scene sc = scene_from(format2_text("base", "    k_n: 1.0e9\n"));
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
    std::string text = with(format2_text(), "count", "3");
    const std::string smooth_front = "  front:\n    mu: 0.0\n";
    text.replace(text.find(smooth_front), smooth_front.size(), "  front:\n    mu: 0.3\n");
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
