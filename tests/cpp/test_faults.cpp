// Nothing lost, nothing corrupt, nothing silently accepted (issue 9): full disks, write failures,
// concurrent writers, special files, outputs equal to inputs, tampered states, impossible sizes.
// Each case asserts the message, the exit status (or the exception) and that no final-named output
// exists. The command-line cases run the real binary (SILO_BINARY).
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <csignal>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "fixture.hpp"
#include "geometry/obstacle.hpp"
#include "io/h5.hpp"
#include "stages/stages.hpp"
#include "io/state_io.hpp"
#include "shell.hpp"

using namespace silo;
using namespace silo::test;
namespace fs = std::filesystem;

namespace {


// Every file in a folder, hidden temporaries included.
std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// A folder with a small scene, its fill and its equilibrated state, made once for the suite.
class Faults : public ::testing::Test {
 protected:
  static fs::path dir_;
  static std::string scene_, eq_;
  static void SetUpTestSuite() {
    std::string tmpl = (fs::temp_directory_path() / "silo-faults-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    scene_ = (dir_ / "scene.yaml").string();
    std::ofstream(scene_) << with(with(base_scene_text(), "count", "20"), "kinetic_energy_per_grain", "1.0e-3");
    const Scene s = Scene::from_file(scene_);
    run_fill(s, (dir_ / "fill.h5").string());
    eq_ = (dir_ / "eq.h5").string();
    run_equilibrate(s, (dir_ / "fill.h5").string(), eq_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // A fresh empty folder for one case's outputs.
  fs::path out_dir(const std::string& name) {
    const fs::path d = dir_ / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }
  static std::string sample_cmd(const std::string& out, const std::string& frames) {
    return std::string(SILO_BINARY) + " sample --scene " + scene_ + " --state " + eq_ + " --out " + out +
           " --frames-out " + frames;
  }
};
fs::path Faults::dir_;
std::string Faults::scene_, Faults::eq_;

}  // namespace

TEST_F(Faults, FullDiskFailsCleanlyAndLeavesNothing) {
  // A real full file system where we may mount one (root); the file-size limit below runs everywhere.
  const fs::path d = out_dir("full");
  if (geteuid() != 0 || mount("tmpfs", d.c_str(), "tmpfs", 0, "size=64k") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root)";
  const Result r = sh(sample_cmd((d / "s.h5").string(), (d / "f.h5").string()));
  const auto left = listing(d);
  umount(d.c_str());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "No space left on device")) << r.output;
  EXPECT_TRUE(contains(r.output, (d / "f.h5").string()) || contains(r.output, (d / "s.h5").string())) << r.output;
  EXPECT_FALSE(contains(r.output, "HDF5-DIAG")) << r.output;
  EXPECT_TRUE(left.empty()) << "left behind: " << (left.empty() ? "" : left[0]);
}

TEST_F(Faults, WriteFailureUnderAFileSizeLimitLeavesNeitherOutput) {
  // ulimit -f 40 (KiB): the frames file (or the state) cannot be written completely.
  const fs::path d = out_dir("fsize");
  const Result r = sh("ulimit -f 40; " + sample_cmd((d / "s.h5").string(), (d / "f.h5").string()));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "File too large")) << r.output;
  EXPECT_TRUE(contains(r.output, "nothing was written")) << r.output;
  EXPECT_TRUE(listing(d).empty()) << "the state and the frames land together or not at all";
}

TEST_F(Faults, FillFailingToWriteLeavesNoState) {
  const fs::path d = out_dir("fill-fsize");
  const Result r = sh("ulimit -f 8; " + std::string(SILO_BINARY) + " fill --scene " + scene_ + " --out " +
                      (d / "fill.h5").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, (d / "fill.h5").string() + ": cannot write the output (File too large)")) << r.output;
  EXPECT_TRUE(listing(d).empty());
}

TEST_F(Faults, TwoConcurrentWritersNeverCorruptTheResult) {
  const fs::path d = out_dir("race");
  const std::string ref_out = (dir_ / "ref-s.h5").string(), ref_frames = (dir_ / "ref-f.h5").string();
  ASSERT_EQ(sh(sample_cmd(ref_out, ref_frames)).status, 0);
  const std::string out = (d / "s.h5").string(), frames = (d / "f.h5").string();
  for (const char* delay : {"0.01", "0.03", "0.06"}) {
    const Result r = sh("(" + sample_cmd(out, frames) + " > " + (dir_ / "a.log").string() + " 2>&1; echo $? > " +
                        (dir_ / "a.rc").string() + ") & sleep " + delay + "; " + sample_cmd(out, frames) +
                        "; b=$?; wait; exit $b");
    EXPECT_EQ(r.status, 0) << r.output;
    std::string a_rc;
    std::ifstream(dir_ / "a.rc") >> a_rc;
    EXPECT_EQ(a_rc, "0");
    // The final files are complete and are the one result both runs compute.
    const State got = read_state(out), ref = read_state(ref_out);
    EXPECT_EQ(got.step, ref.step);
    EXPECT_EQ(got.grains.position, ref.grains.position);
    auto f = h5::open_file(frames), g = h5::open_file(ref_frames);
    EXPECT_EQ(h5::read_doubles(f, "observables/outflow_mass/value"), h5::read_doubles(g, "observables/outflow_mass/value"));
    EXPECT_EQ(h5::read_doubles(f, "particles/exit/position/value"), h5::read_doubles(g, "particles/exit/position/value"));
    EXPECT_EQ(listing(d), (std::vector<std::string>{"f.h5", "s.h5"})) << "no temporary is left";
  }
}

TEST_F(Faults, SpecialFilesAreRefusedAndKept) {
  const fs::path d = out_dir("special");
  const fs::path fifo = d / "pipe", folder = d / "folder";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  fs::create_directory(folder);
  struct Case {
    fs::path path;
    std::string kind;
  };
  std::vector<Case> cases = {{fifo, "is a FIFO"}, {folder, "is a directory"}};
  const fs::path dev = d / "null";
  if (geteuid() == 0 && mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0)
    cases.push_back({dev, "is a character device"});  // the node of /dev/null, made here: /dev/null is never risked
  for (const auto& c : cases) {
    const Result r = sh(sample_cmd(c.path.string(), (d / "f.h5").string()));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_TRUE(contains(r.output, c.path.string() + ": " + c.kind)) << r.output;
    const Result q = sh(sample_cmd((d / "s.h5").string(), c.path.string()));
    EXPECT_EQ(q.status, 2) << q.output;
    EXPECT_FALSE(fs::exists(d / "f.h5") || fs::exists(d / "s.h5"));
  }
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_TRUE(fs::is_directory(folder) && fs::is_empty(folder));
  if (fs::exists(dev)) {
    EXPECT_TRUE(fs::is_character_file(dev));
  }
}

TEST_F(Faults, ASymbolicLinkIsWrittenThrough) {
  const fs::path d = out_dir("link");
  std::ofstream(d / "real.h5") << "old";
  fs::create_symlink("real.h5", d / "link.h5");
  const Result r = sh(sample_cmd((d / "link.h5").string(), (d / "f.h5").string()));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::is_symlink(d / "link.h5"));
  EXPECT_EQ(read_state((d / "link.h5").string()).stage, "sample");
  EXPECT_EQ(read_state((d / "real.h5").string()).stage, "sample");
  fs::create_symlink("missing.h5", d / "dangling.h5");
  const Result q = sh(sample_cmd((d / "dangling.h5").string(), (d / "g.h5").string()));
  EXPECT_EQ(q.status, 2) << q.output;
  EXPECT_TRUE(contains(q.output, "a symbolic link whose target cannot be resolved")) << q.output;
  EXPECT_FALSE(fs::exists(d / "g.h5"));
}

TEST_F(Faults, AnOutputEqualToAnInputOrToAnotherOutputIsRefused) {
  const fs::path d = out_dir("same");
  const fs::path state = d / "eq.h5";
  fs::copy_file(eq_, state);
  const auto before = fs::file_size(state);
  const std::string cmd = std::string(SILO_BINARY) + " sample --scene " + scene_ + " --state " + state.string();
  Result r = sh(cmd + " --out " + (d / "s.h5").string() + " --frames-out " + state.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--state and --frames-out name the same file")) << r.output;
  EXPECT_EQ(fs::file_size(state), before);
  EXPECT_EQ(read_state(state.string()).stage, "equilibrate");
  r = sh(cmd + " --out " + (d / "x.h5").string() + " --frames-out " + (d / "." / "x.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "--out and --frames-out name the same file")) << r.output;
  r = sh(cmd + " --out " + scene_ + " --frames-out " + (d / "f.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(listing(d), std::vector<std::string>{"eq.h5"});
}

TEST_F(Faults, AMissingOutputFolderIsFoundBeforeTheRun) {
  const fs::path d = out_dir("nofolder");
  const Result r = sh(std::string(SILO_BINARY) + " fill --scene " + scene_ + " --out " + (d / "no" / "fill.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, (d / "no").string() + ": the output folder of")) << r.output;
  EXPECT_FALSE(contains(r.output, "[fill] at rest")) << "refused before the fill ran: " << r.output;
  const Result q = sh(sample_cmd((d / "no" / "s.h5").string(), (d / "f.h5").string()));
  EXPECT_EQ(q.status, 2) << q.output;
  EXPECT_TRUE(listing(d).empty()) << "the frames are not written without their state";
}

TEST_F(Faults, IntegerOptionsOutOfRangeAreRefused) {
  const fs::path d = out_dir("ints");
  const std::string o = " --out " + (d / "s.h5").string() + " --frames-out " + (d / "f.h5").string();
  Result r = sh(sample_cmd((d / "s.h5").string(), (d / "f.h5").string()) + " --frames 99999999999999999999");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.output, "option --frames: expected an integer from 1 to")) << r.output;
  r = sh(sample_cmd((d / "s.h5").string(), (d / "f.h5").string()) + " --frames 4611686018427387904 --frame-interval 4");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.output, "sample.frames: 4611686018427387904 frames of 4 steps do not fit")) << r.output;
  r = sh(std::string(SILO_BINARY) + " run --scene " + scene_ + " --state " + eq_ + " --steps 9223372036854775807");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.output, "--steps: 9223372036854775807 more steps after step")) << r.output;
  r = sh(std::string(SILO_BINARY) + " run --scene " + scene_ + " --state " + eq_ + " --steps 1 --steps 2");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.output, "option --steps given twice")) << r.output;
  EXPECT_TRUE(listing(d).empty());
}

TEST_F(Faults, InfoIsValidJsonForAnyState) {
  // A scene name with quotes, and a sparse state whose free surface is undefined (null, not -inf).
  const fs::path d = out_dir("info");
  const std::string quoted = (d / "quoted.yaml").string();
  std::ofstream(quoted) << with(with(with(base_scene_text(), "count", "3"), "kinetic_energy_per_grain", "1.0e-3"), "name",
                                "'my \"quoted\" run'");
  const std::string state = (d / "fill.h5").string();
  run_fill(Scene::from_file(quoted), state);
  const Result r = sh(std::string(SILO_BINARY) + " info --state " + state);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("scene"), "my \"quoted\" run");
  EXPECT_TRUE(j.at("fill_height").is_null()) << r.output;
  EXPECT_EQ(j.at("grains"), 3);
}

// --- tampered states: each refused on reading, naming the dataset ---------------------------------

namespace {
int tampered_copies = 0;
// Rewrites one dataset of a copy of `state` (HDF5 recomputes its checksum: the invariants must catch it).
template <class T>
std::string tampered(const std::string& state, const std::string& dataset, const std::function<void(std::vector<T>&)>& edit) {
  const std::string copy = state + ".tampered" + std::to_string(tampered_copies++) + ".h5";
  fs::copy_file(state, copy, fs::copy_options::overwrite_existing);
  hid_t f = H5Fopen(copy.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  const hid_t type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : std::is_same_v<T, int64_t> ? H5T_NATIVE_INT64 : H5T_NATIVE_UINT64;
  hid_t space = H5Dget_space(ds);
  std::vector<T> v(H5Sget_simple_extent_npoints(space));
  H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  edit(v);
  H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(f);
  return copy;
}

std::string refusal(const std::string& path) {
  try {
    read_state(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A copy of `state` edited by `edit` (HDF5 calls on the open file); `resign`: with its attribute
// checksum recomputed, as a solver writing those values would have (so that the invariants are tested).
std::string edited(const std::string& state, const std::string& suffix, const std::function<void(hid_t)>& edit,
                   bool resign = false) {
  const std::string copy = state + suffix;
  fs::copy_file(state, copy, fs::copy_options::overwrite_existing);
  hid_t f = H5Fopen(copy.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  edit(f);
  if (resign) h5::attr(f, "attribute_checksum", attribute_checksum(f));
  H5Fclose(f);
  return copy;
}
}  // namespace

TEST_F(Faults, TamperedStatesAreRefusedNamingTheDataset) {
  // A state with contact histories: the equilibrated one has pairs in contact.
  const State st = read_state(eq_);
  ASSERT_GE(st.pairs.size(), 2u) << "the test needs a state with at least two stored contacts";
  using I = std::vector<int64_t>;
  using D = std::vector<double>;
  struct Case {
    std::string path, expect;
  };
  const std::vector<Case> cases = {
      {tampered<int64_t>(eq_, "contacts/pairs", [](I& v) { v[0] = -230, v[1] = 511; }), "contacts/pairs: row 0 (-230, 511)"},
      {tampered<int64_t>(eq_, "contacts/pairs", [](I& v) { v[1] = 99999; }), "the higher id is neither a grain nor"},
      {tampered<int64_t>(eq_, "contacts/pairs", [](I& v) { v[1] = v[0]; }), "a grain cannot touch itself"},
      {tampered<int64_t>(eq_, "contacts/pairs", [](I& v) { v[2] = v[0], v[3] = v[1]; }), "pairs must be sorted and unique"},
      {tampered<int64_t>(eq_, "grains/id", [](I& v) { v[5] = 6; }), "grains/id: row 5 holds id 6"},
      {tampered<double>(eq_, "grains/diameter", [](D& v) { v[3] = -1.0; }), "grains/diameter: grain 3 has diameter -1"},
      {tampered<double>(eq_, "grains/position", [](D& v) { v[3] = NAN; }), "grains/position: grain 1"},
      {tampered<double>(eq_, "grains/velocity", [](D& v) { v[0] = INFINITY; }), "grains/velocity: grain 0 has a non-finite"},
      {tampered<uint64_t>(eq_, "rng", [](std::vector<uint64_t>& v) { v.assign(4, 0); }), "rng: the all-zero state"},
  };
  for (const auto& c : cases) {
    const std::string m = refusal(c.path);
    EXPECT_TRUE(contains(m, c.path + ": ")) << m;
    EXPECT_TRUE(contains(m, c.expect)) << "expected '" << c.expect << "' in: " << m;
  }
  // A negative step (an attribute), re-signed as a solver would have: the invariant refuses it.
  const std::string neg = edited(eq_, ".negstep.h5", [](hid_t f) { h5::attr(f, "step", (int64_t)-5); }, true);
  EXPECT_TRUE(contains(refusal(neg), neg + ": step: negative step -5")) << refusal(neg);
}

// --- states read whole or not at all (issue 21, item 2) -------------------------------------------

TEST_F(Faults, AnEditedAttributeIsRefusedByTheAttributeChecksum) {
  // The outflow count and the step are attributes: without the checksum they were taken as they were.
  const std::string count = edited(eq_, ".count.h5", [](hid_t f) {
    h5::attr(h5::open_group(f, "counters"), "outflow_count", (int64_t)12345);
  });
  const std::string step = edited(eq_, ".step.h5", [](hid_t f) { h5::attr(f, "step", (int64_t)-5); });
  const std::string scene = edited(eq_, ".scene.h5", [](hid_t f) {
    const std::string text = h5::read_string(f, "scene");
    H5Ldelete(f, "scene", H5P_DEFAULT);
    h5::write_string(f, "scene", text + "\n");  // the same scene, one byte more: still not what was written
  });
  for (const std::string& path : {count, step, scene})
    EXPECT_TRUE(contains(refusal(path), path + ": attribute_checksum: the attributes (step, time, stage, outlet_open, "
                                                "counters/...) or the stored scene differ from what was written"))
        << refusal(path);
  // Through the binary: one line, exit 2, no output.
  const fs::path d = out_dir("edited-count");
  const Result r = sh(std::string(SILO_BINARY) + " sample --scene " + scene_ + " --state " + count + " --out " +
                      (d / "s.h5").string() + " --frames-out " + (d / "f.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(r.output, "silo: error: " + count + ": attribute_checksum: the attributes (step, time, stage, outlet_open, "
                      "counters/...) or the stored scene differ from what was written (edited after the solver wrote "
                      "it?)\n");
  EXPECT_TRUE(listing(d).empty());
  // The checksum is the one docs/output-format.md defines: FNV-1a 64 over (name, value) entries.
  auto f = h5::open_file(eq_);
  EXPECT_EQ(h5::attr_string(f, "attribute_checksum"), attribute_checksum(f));
  EXPECT_EQ(h5::attr_string(f, "attribute_checksum").rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(h5::attr_string(f, "attribute_checksum").size(), 8u + 16u);
}

TEST_F(Faults, AVersionThatDisagreesWithTheLayoutIsRefusedNamingBoth) {
  // Version 3's layout (it has the checksum) said to be version 1 or 2.
  for (int64_t v : {1, 2}) {
    const std::string path = edited(eq_, ".v" + std::to_string(v) + ".h5", [&](hid_t f) { h5::attr(f, "format_version", v); });
    EXPECT_TRUE(contains(refusal(path), path + ": format_version: the attribute says version " + std::to_string(v) +
                                            ", the layout is version 3's (it has attribute_checksum); refused rather "
                                            "than read by the wrong reader"))
        << refusal(path);
  }
  // Version 2's layout (surface histories by name, no checksum) said to be version 1: the version-1
  // reader would have looked for walls/ and run with no history at all.
  const std::string v2as1 = edited(eq_, ".v2as1.h5", [](hid_t f) {
    H5Adelete(f, "attribute_checksum");
    h5::attr(f, "format_version", (int64_t)1);
  });
  EXPECT_TRUE(contains(refusal(v2as1), v2as1 + ": format_version: the attribute says version 1, the layout is version "
                                                "2's (it has surfaces/)"))
      << refusal(v2as1);
  // Version 3 without its checksum: the layout is version 2's.
  const std::string bare = edited(eq_, ".nosum.h5", [](hid_t f) { H5Adelete(f, "attribute_checksum"); });
  EXPECT_TRUE(contains(refusal(bare), bare + ": format_version: the attribute says version 3, the layout is version "
                                              "2's (it has surfaces/)"))
      << refusal(bare);
  // Through the binary.
  const Result r = sh(std::string(SILO_BINARY) + " info --state " + v2as1);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "silo: error: " + v2as1 + ": format_version: the attribute says version 1")) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  // A genuine version 2 file (what the solver wrote before the checksum) is still read, whole.
  const std::string v2 = edited(eq_, ".v2.h5", [](hid_t f) {
    H5Adelete(f, "attribute_checksum");
    h5::attr(f, "format_version", (int64_t)2);
  });
  const State a = read_state(v2), b = read_state(eq_);
  EXPECT_EQ(a.surface_shear, b.surface_shear);
  EXPECT_EQ(a.outflow_count, b.outflow_count);
}

TEST_F(Faults, AMissingOrAnExtraHistoryIsRefusedByName) {
  // The scene's left, right and base surfaces are frictional (mu = 0.4): each must have its history.
  ASSERT_EQ(read_state(eq_).surface_shear.size(), 3u);
  const std::string gone = edited(eq_, ".nobase.h5", [](hid_t f) { H5Ldelete(f, "surfaces/base", H5P_DEFAULT); });
  EXPECT_TRUE(contains(refusal(gone), gone + ": surfaces/base/shear: missing (the stored scene's base surface is "
                                              "frictional, mu = 0.4, so the state must carry its tangential history)"))
      << refusal(gone);
  // A history for a frictionless wall would be dropped unread by the solver: refused too.
  const std::string extra = edited(eq_, ".front.h5", [](hid_t f) {
    const std::vector<double> base = h5::read_doubles(f, "surfaces/base/shear");
    h5::write(f, "surfaces/front/shear", base, {base.size() / 3, 3});
  });
  EXPECT_TRUE(contains(refusal(extra), extra + ": surfaces/front/shear: a history for the frictionless front surface "
                                                "(mu = 0), which keeps none"))
      << refusal(extra);
  // Version 1 (walls/): the same rule, by the old names.
  const std::string v1 = edited(eq_, ".v1.h5", [](hid_t f) {
    H5Adelete(f, "attribute_checksum");
    h5::attr(f, "format_version", (int64_t)1);
    H5Gclose(H5Gcreate2(f, "walls", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    for (const auto& [now, then] : {std::pair<const char*, const char*>{"left", "side_left"}, {"base", "base"}}) {
      H5Gclose(H5Gcreate2(f, (std::string("walls/") + then).c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      H5Lmove(f, (std::string("surfaces/") + now + "/shear").c_str(), f, (std::string("walls/") + then + "/shear").c_str(),
              H5P_DEFAULT, H5P_DEFAULT);
    }
    H5Ldelete(f, "surfaces", H5P_DEFAULT);
  });
  EXPECT_TRUE(contains(refusal(v1), v1 + ": walls/side_right/shear: missing (the stored scene's right surface is frictional"))
      << refusal(v1);
  // Both layouts at once.
  const std::string both = edited(eq_, ".both.h5", [](hid_t f) {
    H5Gclose(H5Gcreate2(f, "walls", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  });
  EXPECT_TRUE(contains(refusal(both), both + ": walls: version 1's wall histories beside version 3's attribute_checksum"))
      << refusal(both);
  // Through the binary: refused before anything runs, nothing written.
  const fs::path d = out_dir("nobase");
  const Result q = sh(std::string(SILO_BINARY) + " run --scene " + scene_ + " --state " + gone + " --steps 10 --out " +
                      (d / "s.h5").string());
  EXPECT_EQ(q.status, 2) << q.output;
  EXPECT_EQ(q.output, "silo: error: " + gone + ": surfaces/base/shear: missing (the stored scene's base surface is "
                      "frictional, mu = 0.4, so the state must carry its tangential history)\n");
  EXPECT_TRUE(listing(d).empty());
}

TEST_F(Faults, AFlippedBitIsRefusedByTheChecksum) {
  const std::string copy = eq_ + ".flipped.h5";
  fs::copy_file(eq_, copy, fs::copy_options::overwrite_existing);
  haddr_t offset = 0;
  hsize_t size = 0;
  {
    auto f = h5::open_file(copy);
    hid_t ds = H5Dopen2(f, "grains/position", H5P_DEFAULT);
    hsize_t origin[2] = {0, 0};
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(ds, origin, &mask, &offset, &size), 0);
    H5Dclose(ds);
  }
  ASSERT_GT(size, 8u);
  {
    std::fstream io(copy, std::ios::in | std::ios::out | std::ios::binary);
    io.seekg((std::streamoff)(offset + size / 2));
    char c;
    io.get(c);
    io.seekp((std::streamoff)(offset + size / 2));
    io.put(char(c ^ 0x10));
  }
  const std::string m = refusal(copy);
  EXPECT_TRUE(contains(m, "grains/position")) << m;
  EXPECT_TRUE(contains(m, "checksum")) << m;
}

// --- impossible scenes ------------------------------------------------------------------------------

namespace {
std::string replace_first(std::string s, const std::string& from, const std::string& to) {
  const size_t pos = s.find(from);
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

std::string scene_error(const std::string& text) {
  try {
    check_feasible(Scene::from_yaml(text, "bad.yaml"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ImpossibleScenes, AGrainCountThatCannotFitIsRefusedBeforeAnyAllocation) {
  std::string t = with(with(base_scene_text(), "width", "20"), "top_y", "32");
  const std::string m = scene_error(with(t, "count", "10000000"));
  EXPECT_TRUE(contains(m, "bad.yaml: grains.count: 10000000 grains cannot settle in this silo")) << m;
  // W = 20, t = 1.2, below y = 30.9: 0.64 * 20 * 30.9 * 1.2 / (pi/6 <d^3> = pi/6 * 1.01) = 897 grains.
  EXPECT_TRUE(contains(m, "at most 897 at random close packing")) << m;
  EXPECT_TRUE(contains(scene_error(with(t, "count", "1000")), "grains.count: 1000 grains cannot settle"));
  EXPECT_EQ(scene_error(with(t, "count", "800")), "");
}

TEST(ImpossibleScenes, DuplicatedKeysAndNonTextNamesAreRefused) {
  std::string t = with(base_scene_text(), "width", "20\n  width: 30");
  EXPECT_TRUE(contains(scene_error(t), "bad.yaml: silo.width: key given twice (lines 9 and 10)")) << scene_error(t);
  EXPECT_TRUE(contains(scene_error(base_scene_text() + "name: other\n"), "name: key given twice")) << scene_error(t);
  EXPECT_TRUE(contains(scene_error(with(base_scene_text(), "name", "[1, 2]")), "name: expected a plain text name"));
}

TEST(ImpossibleScenes, DurationsBeyondTheStepCounterAreRefused) {
  // lround(1e20 / 1e-4) overflows: it used to come back as one step, and equilibrate ran 1 step.
  std::string m = scene_error(with(base_scene_text(), "max_time", "1.0e+21"));  // the fill's
  EXPECT_TRUE(contains(m, "bad.yaml: fill.max_time: 1e+21 time units are 1e+25 steps")) << m;
  std::string t = replace_first(base_scene_text(), "  time: 1\n", "  time: 1.0e+20\n");
  t = replace_first(t, "  max_time: 10\n", "  max_time: 1.0e+21\n");
  m = scene_error(t);
  EXPECT_TRUE(contains(m, "bad.yaml: equilibrate.time: 1e+20 time units are 1e+24 steps")) << m;
}

TEST(ImpossibleScenes, NoGravityIsRefusedWithItsReason) {
  EXPECT_TRUE(contains(scene_error(with(base_scene_text(), "gravity", "0")), "bad.yaml: gravity: the fill settles"));
}

TEST(ImpossibleScenes, AnObstacleAboveTheFillIsRefused) {
  // 1 grain: the loose lattice is one row, below y = 1.2; an obstacle with its lowest point at 10 is above it.
  const std::string m = scene_error(base_scene_text() + obstacle_block(4, 10));
  EXPECT_TRUE(contains(m, "bad.yaml: obstacle.h_o: the obstacle's lowest point (y = 10) lies above the top of the fill"))
      << m;
  EXPECT_EQ(scene_error(with(base_scene_text(), "count", "200") + obstacle_block(4, 3)), "");
}

TEST_F(Faults, ChangingTheTimeStepBetweenStagesIsRefused) {
  const Scene other = Scene::from_yaml(with(with(with(base_scene_text(), "count", "20"), "kinetic_energy_per_grain", "1.0e-3"),
                                            "dt", "5.0e-5"),
                                       "other.yaml");
  try {
    resume(other, read_state(eq_), eq_);
    FAIL() << "a state made with dt = 1e-4 continued with dt = 5e-5";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "integration.dt is 0.0001 in the state's scene, 5e-05 here")) << e.what();
  }
}

// --- causes in the messages (issue 21, item 5) -----------------------------------------------------

TEST_F(Faults, CoincidentOrDeeplyOverlappingGrainsInAStateAreNamed) {
  const std::string same = tampered<double>(eq_, "grains/position", [](std::vector<double>& v) {
    for (int c = 0; c < 3; ++c) v[3 + c] = v[c];  // grain 1 where grain 0 is
  });
  const std::string m = refusal(same);
  EXPECT_TRUE(contains(m, same + ": grains/position: grains 0 and 1 are coincident (both at (")) << m;
  EXPECT_TRUE(contains(m, "two grains cannot be at one position")) << m;
  const std::string deep = tampered<double>(eq_, "grains/position", [](std::vector<double>& v) {
    v[3] = v[0] + 0.5, v[4] = v[1], v[5] = v[2];  // centres 0.5 apart: overlap about 0.5
  });
  EXPECT_TRUE(contains(refusal(deep), deep + ": grains/position: grains 0 and 1 overlap by ")) << refusal(deep);
  EXPECT_TRUE(contains(refusal(deep), "more than integration.max_overlap = 0.05")) << refusal(deep);
  // Through the binary: exit 2 before the run (it used to end as a non-finite position), no output.
  const fs::path d = out_dir("coincident");
  const Result r = sh(std::string(SILO_BINARY) + " run --scene " + scene_ + " --state " + same + " --steps 10 --out " +
                      (d / "s.h5").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "silo: error: " + same + ": grains/position: grains 0 and 1 are coincident")) << r.output;
  EXPECT_FALSE(contains(r.output, "non-finite")) << r.output;
  EXPECT_TRUE(listing(d).empty());
}

TEST(ImpossibleScenes, AnObstacleClosingASideIsRefusedNamingTheKey) {
  // W = 10: a circle of diameter 9.5 leaves 0.25 on each side, less than d_min = 0.9: a closed silo.
  std::string m = scene_error(with(base_scene_text(), "count", "50") + obstacle_block(9.5, 3));
  EXPECT_TRUE(contains(m, "bad.yaml: obstacle.diameter: the obstacle leaves a gap of 0.25 to the ")) << m;
  EXPECT_TRUE(contains(m, "side wall, narrower than the smallest grain (grains.diameter_min = 0.9): no grain passes "
                          "there nor on the other side (a closed silo)"))
      << m;
  // A gap of exactly d_min passes; 8.2 leaves 0.9.
  EXPECT_EQ(scene_error(with(base_scene_text(), "count", "50") + obstacle_block(8.2, 3)), "");
  // One side only: a bar turned so that its right end comes within 0.5 of the wall, its left end 1.4 away.
  const std::string bar = "obstacle:\n  shape: bar\n  diameter: 9\n  height: 0.6\n  rotation: 0\n  h_o: 3\n"
                          "  h_o_reference: lowest_point\n  bump_diameter: 0.3\n  mu: 0.4\n";
  Scene sc = Scene::from_yaml(with(base_scene_text(), "count", "50") + bar, "bar.yaml");
  const ObstacleExtent e = obstacle_extent(*sc.obstacle);
  ASSERT_NEAR(e.x_max, 4.5, 1e-9);  // the bar's envelope: its length / 2
  m = scene_error(with(base_scene_text(), "count", "50") + bar);
  EXPECT_TRUE(contains(m, "obstacle.diameter: the obstacle leaves a gap of 0.5 to the right side wall")
              || contains(m, "obstacle.diameter: the obstacle leaves a gap of 0.5 to the left side wall")) << m;
  // silo check refuses it too, through the binary.
  const fs::path d = fs::temp_directory_path() / ("silo-closed-" + std::to_string(getpid()) + ".yaml");
  std::ofstream(d) << with(base_scene_text(), "count", "50") + obstacle_block(9.5, 3);
  const Result r = sh(std::string(SILO_BINARY) + " check --scene " + d.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "silo: error: " + d.string() + ": obstacle.diameter: the obstacle leaves a gap of")) << r.output;
  fs::remove(d);
}

TEST(ImpossibleScenes, AFillNeedingMoreMemoryThanTheMachineHasIsRefusedWithTheEstimate) {
  // 2e10 grains fit at random close packing below top_y = 2e9 (W = 10), and need tens of TiB: refused
  // by silo check and by the fill before anything is allocated (it used to end in std::bad_alloc).
  const std::string text = with(with(base_scene_text(), "count", "20000000000"), "top_y", "2.0e+9");
  const Scene sc = Scene::from_yaml(text, "big.yaml");
  const MemoryEstimate e = memory_estimate(sc);
  EXPECT_GT(e.fill, 2e10 * 1000);  // at least 1 kB a grain (measured about 1.0 kB at 18 560 grains)
  const fs::path dir = fs::temp_directory_path() / ("silo-big-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "big.yaml") << text;
  for (const std::string& cmd : {" check --scene " + (dir / "big.yaml").string(),
                                " fill --scene " + (dir / "big.yaml").string() + " --out " + (dir / "fill.h5").string()}) {
    const Result r = sh(std::string(SILO_BINARY) + cmd);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "silo: error: " + (dir / "big.yaml").string() + ": grains.count: the fill needs about ")) << r.output;
    EXPECT_TRUE(contains(r.output, " TiB of memory (docs/reliability.md, \"Memory\"), this machine has ")) << r.output;
    EXPECT_TRUE(contains(r.output, "; lower grains.count or run it where there is more memory")) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(contains(r.output, "bad_alloc")) << r.output;
  }
  EXPECT_EQ(listing(dir), std::vector<std::string>{"big.yaml"});
  fs::remove_all(dir);
}

TEST_F(Faults, TheMemoryEstimateBoundsTheMeasuredPeak) {
  // The fill's resident peak (GNU time's maximum RSS) against silo check's estimate: a fill of one
  // grain gives the program's own size on this machine, one of 1000 what the grains add. The estimate's
  // part for the grains bounds what they add, and the whole is not wildly above the peak (3 x).
  if (!fs::exists("/usr/bin/time")) GTEST_SKIP() << "no /usr/bin/time";
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer's shadow memory and quarantine are not the solver's own";
#endif
  const fs::path d = out_dir("memory");
  auto measure = [&](long count) {
    const std::string scene = (d / ("scene" + std::to_string(count) + ".yaml")).string();
    std::ofstream(scene) << with(with(with(base_scene_text(), "count", std::to_string(count)), "kinetic_energy_per_grain",
                                      "1.0e-3"), "top_y", "150");
    const Result check = sh(std::string(SILO_BINARY) + " check --format json --scene " + scene + " 2>/dev/null");
    EXPECT_EQ(check.status, 0) << check.output;
    const double estimate = nlohmann::json::parse(check.output).at("memory").at("fill_bytes").get<double>();
    const Result r = sh("/usr/bin/time -f 'peak_kib=%M' " + std::string(SILO_BINARY) + " fill --scene " + scene + " --out " +
                        (d / "fill.h5").string());
    EXPECT_EQ(r.status, 0) << r.output;
    const size_t at = r.output.rfind("peak_kib=");
    EXPECT_NE(at, std::string::npos) << r.output;
    const double peak = at == std::string::npos ? 0 : 1024 * std::stod(r.output.substr(at + 9));
    std::printf("[measured] fill of %ld grains: peak resident %.2f MiB, estimate %.2f MiB\n", count, peak / 1048576,
                estimate / 1048576);
    return std::make_pair(peak, estimate);
  };
  const auto [peak1, estimate1] = measure(1);
  const auto [peak, estimate] = measure(1000);
  EXPECT_LE(peak - peak1, estimate - estimate1) << "the grains took more than the estimate gives them";
  EXPECT_LE(peak, estimate + std::max(0.0, peak1 - estimate1)) << "the program's own size is this machine's";
  EXPECT_GE(3 * peak, estimate);
}

// --- faults injected on purpose (issue 21, item 7) -------------------------------------------------
// SILO_FAULT_BINARY is the command line built with a test-only hook: SILO_TEST_KILL_AT=POINT[:K] makes
// it raise SIGKILL on itself at the K-th passage through POINT of a write (output.hpp). `silo sample`
// stages the frames (passage 1), then the state (2), then renames them, frames first.

namespace {
bool hidden_temporary(const std::string& name) {
  return name.size() > 4 && name[0] == '.' && name.compare(name.size() - 4, 4, ".tmp") == 0;
}
std::vector<std::string> final_names(const fs::path& dir) {
  std::vector<std::string> out;
  for (const std::string& n : listing(dir))
    if (!hidden_temporary(n)) out.push_back(n);
  return out;
}
long temporaries(const fs::path& dir) {
  const auto all = listing(dir);
  return std::count_if(all.begin(), all.end(), hidden_temporary);
}
std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
// The steps of a sample set's frames.
std::vector<int64_t> frame_steps(const fs::path& frames) {
  return h5::read_ints(h5::open_file(frames.string()), "observables/outflow_count/step");
}
}  // namespace

TEST_F(Faults, KilledInsideTheWriteWindowLeavesNoFinalNameAndTheOldSetWhole) {
  const fs::path d = out_dir("kill-write");
  const std::string out = (d / "s.h5").string(), frames = (d / "f.h5").string();
  // An older set in place: the state and frames a first run wrote.
  ASSERT_EQ(sh(sample_cmd(out, frames)).status, 0);
  const std::string old_state = bytes_of(out), old_frames = bytes_of(frames);
  // Then the same command again, each time killed at one point before any rename.
  for (const char* point : {"write:1", "staged:1", "write:2", "staged:2"}) {
    std::string cmd = sample_cmd(out, frames);
    cmd.replace(0, std::string(SILO_BINARY).size(), SILO_FAULT_BINARY);
    const Result r = sh("SILO_TEST_KILL_AT=" + std::string(point) + " " + cmd);
    EXPECT_EQ(r.status, 128 + SIGKILL) << point << ": " << r.output;
    // Only hidden temporaries are new: the final names are the older set's, byte for byte.
    EXPECT_EQ(final_names(d), (std::vector<std::string>{"f.h5", "s.h5"})) << point;
    EXPECT_TRUE(bytes_of(out) == old_state) << point;  // (not EXPECT_EQ: it would print the bytes)
    EXPECT_TRUE(bytes_of(frames) == old_frames) << point;
    EXPECT_GE(temporaries(d), 1) << point << ": the killed writer's temporary (nothing removes it at a kill -9)";
  }
  // The next run of the command finishes the set and removes the dead writers' temporaries.
  ASSERT_EQ(sh(sample_cmd(out, frames)).status, 0);
  EXPECT_EQ(listing(d), (std::vector<std::string>{"f.h5", "s.h5"}));
  EXPECT_TRUE(bytes_of(out) == old_state) << "the same set again, byte for byte";
  EXPECT_TRUE(bytes_of(frames) == old_frames);
}

TEST_F(Faults, TheSameCommandWritesTheSameBytes) {
  // HDF5 stamps objects with their creation time unless told not to: two runs a second apart used to
  // differ in those bytes only. Now a rerun (a redone job, a resumed pipeline) is the same file.
  const fs::path d = out_dir("same-bytes");
  ASSERT_EQ(sh(sample_cmd((d / "s1.h5").string(), (d / "f1.h5").string())).status, 0);
  sh("sleep 1.1");
  ASSERT_EQ(sh(sample_cmd((d / "s2.h5").string(), (d / "f2.h5").string())).status, 0);
  EXPECT_TRUE(bytes_of(d / "s1.h5") == bytes_of(d / "s2.h5"));
  EXPECT_TRUE(bytes_of(d / "f1.h5") == bytes_of(d / "f2.h5"));
}

TEST_F(Faults, KilledBetweenTheTwoRenamesLeavesTheNewFramesAloneNeverBesideAnOlderState) {
  const fs::path d = out_dir("kill-renames");
  const std::string out = (d / "s.h5").string(), frames = (d / "f.h5").string();
  // Set 1 in place, then set 2 (from set 1's state) to the same names, killed between its renames.
  ASSERT_EQ(sh(sample_cmd(out, frames)).status, 0);
  const fs::path set1 = d / "set1-state.h5";
  fs::copy_file(out, set1);
  const std::vector<int64_t> steps1 = frame_steps(frames);
  auto second = [&](const std::string& binary) {
    return binary + " sample --scene " + scene_ + " --state " + set1.string() + " --out " + out + " --frames-out " + frames;
  };
  const Result r = sh("SILO_TEST_KILL_AT=between-renames " + second(SILO_FAULT_BINARY));
  EXPECT_EQ(r.status, 128 + SIGKILL) << r.output;
  // The new frames are in place, complete; the older state is gone, the new one only a temporary:
  // never set 2's frames beside set 1's state.
  EXPECT_EQ(final_names(d), (std::vector<std::string>{"f.h5", "set1-state.h5"}));
  EXPECT_EQ(temporaries(d), 1);
  const std::vector<int64_t> steps2 = frame_steps(frames);
  ASSERT_EQ(steps2.size(), steps1.size());
  EXPECT_EQ(steps2.front(), steps1.back() + (steps1[1] - steps1[0])) << "the frames are set 2's";
  // Rerun (what the pipeline does for a job without all its outputs): the set lands whole.
  const Result again = sh(second(SILO_BINARY));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(listing(d), (std::vector<std::string>{"f.h5", "s.h5", "set1-state.h5"}));
  EXPECT_EQ(read_state(out).step, steps2.back());
  EXPECT_EQ(frame_steps(frames), steps2);
}

TEST_F(Faults, AKilledFillLeavesNoStateAndItsTemporaryIsRemovedByTheNextFill) {
  const fs::path d = out_dir("kill-fill");
  const std::string fill = (d / "fill.h5").string();
  for (const char* point : {"write", "staged"}) {
    const Result r = sh("SILO_TEST_KILL_AT=" + std::string(point) + " " + SILO_FAULT_BINARY + " fill --scene " + scene_ +
                        " --out " + fill);
    EXPECT_EQ(r.status, 128 + SIGKILL) << point << ": " << r.output;
    EXPECT_TRUE(final_names(d).empty()) << point;
    EXPECT_EQ(temporaries(d), 1) << point << " (the one of the kill before is removed by this fill)";
  }
  ASSERT_EQ(sh(std::string(SILO_BINARY) + " fill --scene " + scene_ + " --out " + fill).status, 0);
  EXPECT_EQ(listing(d), std::vector<std::string>{"fill.h5"});
}

TEST_F(Faults, TheSolverOfThePipelineHasNoFaultHook) {
  // `silo` itself has no hook: the variable changes nothing.
  const fs::path d = out_dir("no-hook");
  const Result r = sh("SILO_TEST_KILL_AT=write " + std::string(SILO_BINARY) + " fill --scene " + scene_ + " --out " +
                      (d / "fill.h5").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(listing(d), std::vector<std::string>{"fill.h5"});
}
