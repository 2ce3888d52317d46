// Bad input gets a clear error naming the file and the key; nothing that looks finished is left.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fixture.hpp"
#include "io/h5.hpp"
#include "stages/stages.hpp"
#include "io/state_io.hpp"

using namespace silo;
using namespace silo::test;

namespace {
std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size())) s.replace(pos, from.size(), to);
  return s;
}

// 20 grains, at rest as soon as they stop bouncing: these tests need a state file, not a fine packing.
std::string small_fill_scene() {
  return with(with(base_scene_text(), "count", "20"), "kinetic_energy_per_grain", "1.0e-3");
}
}  // namespace

TEST(SceneInput, TheBaseSceneParses) { EXPECT_EQ(parse_error(base_scene_text()), ""); }

TEST(SceneInput, UnknownKeyIsNamed) {
  const std::string msg = parse_error(base_scene_text() + "colour: blue\n");
  EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("colour: unknown key"), std::string::npos) << msg;
}

TEST(SceneInput, UnknownNestedKeyIsNamedWithItsSection) {
  std::string t = base_scene_text();
  t = with(t, "aperture", "4\n  apertures: 5");
  EXPECT_NE(parse_error(t).find("silo.apertures: unknown key"), std::string::npos);
}

TEST(SceneInput, MissingKeyIsNamed) {
  std::string t = replace_all(base_scene_text(), "  gamma_n: 200\n", "");
  EXPECT_NE(parse_error(t).find("contact.gamma_n: missing key"), std::string::npos) << parse_error(t);
}

TEST(SceneInput, OutOfRangeValues) {
  EXPECT_NE(parse_error(with(base_scene_text(), "width", "-3")).find("silo.width: expected a positive number"),
            std::string::npos);
  EXPECT_NE(parse_error(with(base_scene_text(), "aperture", "12")).find("not narrower than the silo width"),
            std::string::npos);
  EXPECT_NE(parse_error(with(base_scene_text(), "count", "abc")).find("grains.count: expected an integer"),
            std::string::npos);
  EXPECT_NE(parse_error(with(base_scene_text(), "criterion", "forever")).find("expected one of"), std::string::npos);
}

TEST(SceneInput, ObstacleCuttingAWallOrTheBase) {
  EXPECT_NE(parse_error(base_scene_text() + obstacle_block(12, 3)).find("cuts the side walls"), std::string::npos);
  std::string centre = base_scene_text() + obstacle_block(4, 1);
  centre = replace_all(centre, "lowest_point", "centre");
  EXPECT_NE(parse_error(centre).find("cuts the base"), std::string::npos);
}

TEST(SceneInput, TimeStepThatDoesNotResolveTheCollisionIsRefusedWithBothNumbers) {
  const Scene s = scene_from(with(base_scene_text(), "dt", "5.0e-4"));
  try {
    s.check_time_step();
    FAIL() << "dt = 5e-4 resolves t_c = 1.37e-3 in 2.7 steps and must be refused";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t_c = 0.00137"), std::string::npos) << m;
    EXPECT_NE(m.find("2.7"), std::string::npos) << m;
    EXPECT_NE(m.find("min_steps_per_collision = 10"), std::string::npos) << m;
  }
}

TEST(SceneInput, MoreGrainsThanFitAreRefused) {
  // 4000 grains in a 10-wide silo cannot settle below top_y = 30 even at random close packing: refused
  // when the scene is read, naming the key, before anything is allocated.
  EXPECT_NE(parse_error(with(base_scene_text(), "count", "4000")).find("grains.count: 4000 grains cannot settle"),
            std::string::npos);
  // 400 fit at random close packing, not as poured: the fill fails (here at its time limit) and
  // writes no state.
  Scene s = scene_from(with(base_scene_text(), "count", "400"));
  const auto dir = std::filesystem::temp_directory_path() / "silo-too-many";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  s.fill.max_time = 0.01;
  EXPECT_THROW(run_fill(s, (dir / "fill.h5").string()), std::runtime_error);
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "no state and no temporary are left";
  std::filesystem::remove_all(dir);
}

TEST(StateInput, MissingTruncatedAndForeignFiles) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto missing = (dir / "silo-no-such-state.h5").string();
  EXPECT_THROW(read_state(missing), InputError);

  const auto junk = (dir / "silo-junk-state.h5").string();
  std::ofstream(junk) << "this is not HDF5";
  try {
    read_state(junk);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a readable HDF5 file"), std::string::npos);
  }

  const auto foreign = (dir / "silo-foreign.h5").string();
  {
    h5::AtomicFile f(foreign);
    h5::attr(f, "format", std::string("something-else"));
    f.commit();
  }
  try {
    read_state(foreign);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a silo state file"), std::string::npos);
  }
  const auto version = (dir / "silo-version.h5").string();
  {
    h5::AtomicFile f(version);
    h5::attr(f, "format", std::string("silo-state"));
    h5::attr(f, "format_version", (int64_t)99);
    f.commit();
  }
  try {
    read_state(version);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("format version 99"), std::string::npos);
  }
  for (auto& p : {junk, foreign, version}) std::filesystem::remove(p);
}

TEST(StateInput, TruncatedStateFileIsRefused) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto good = (dir / "silo-trunc-good.h5").string(), cut = (dir / "silo-trunc-cut.h5").string();
  Scene s = scene_from(small_fill_scene());
  run_fill(s, good);
  const auto size = std::filesystem::file_size(good);
  std::filesystem::copy_file(good, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, size / 2);
  EXPECT_THROW(read_state(cut), InputError);
  std::filesystem::remove(good);
  std::filesystem::remove(cut);
}

TEST(StateInput, StateFromAnotherSceneIsRefusedNamingTheKey) {
  const auto dir = std::filesystem::temp_directory_path();
  const auto path = (dir / "silo-other-scene.h5").string();
  Scene s = scene_from(small_fill_scene());
  run_fill(s, path);
  const Scene other = scene_from(with(small_fill_scene(), "k_n", "2.0e6"));
  try {
    resume(other, read_state(path), path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("contact.k_n"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}
