#include "state_io.hpp"

#include <algorithm>
#include <cmath>

#include "h5.hpp"
#include "obstacle.hpp"

namespace silo {

namespace {
std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (auto& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
  return out;
}
std::vector<Vec3> unflatten(const std::vector<double>& v) {
  std::vector<Vec3> out(v.size() / 3);
  for (size_t i = 0; i < out.size(); ++i) out[i] = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  return out;
}
}  // namespace

void write_state(const std::string& path, const Simulation& sim, const std::string& stage, const Rng& rng) {
  h5::AtomicFile f(path);
  write_state(f, sim, stage, rng);
  f.commit();
}

void write_state(hid_t f, const Simulation& sim, const std::string& stage, const Rng& rng) {
  h5::attr(f, "format", std::string("silo-state"));
  h5::attr(f, "format_version", state_format_version);
  h5::attr(f, "stage", stage);
  h5::attr(f, "step", (int64_t)sim.step_count());
  h5::attr(f, "time", sim.time());
  h5::attr(f, "solver_version", std::string(SILO_VERSION));
  h5::attr(f, "outlet_open", (int64_t)sim.outlet_open());
  h5::write_string(f, "scene", sim.scene().text);

  const auto s = sim.grains_by_id();
  const hsize_t n = s.position.size();
  std::vector<int64_t> ids(n);
  for (hsize_t i = 0; i < n; ++i) ids[i] = (int64_t)i;
  h5::write(f, "grains/id", ids, {n});
  h5::write(f, "grains/position", flatten(s.position), {n, 3});
  h5::write(f, "grains/velocity", flatten(s.velocity), {n, 3});
  h5::write(f, "grains/omega", flatten(s.omega), {n, 3});
  h5::write(f, "grains/force", flatten(s.force), {n, 3});
  h5::write(f, "grains/torque", flatten(s.torque), {n, 3});
  h5::write(f, "grains/diameter", s.diameter, {n});

  const auto pairs = sim.pair_histories();
  std::vector<int64_t> keys;
  std::vector<Vec3> shear;
  for (auto& p : pairs) keys.push_back(p.lo), keys.push_back(p.hi), shear.push_back(p.shear);
  h5::write(f, "contacts/pairs", keys, {(hsize_t)pairs.size(), 2});
  h5::write(f, "contacts/shear", flatten(shear), {(hsize_t)pairs.size(), 3});
  for (const auto& [name, shear] : sim.surface_histories()) h5::write(f, "surfaces/" + name + "/shear", flatten(shear), {n, 3});
  if (sim.effects().obstacle) {
    // The outline as the solver built it: readers (the LAMMPS deck, the figures) take it from here.
    const FixedGrains& b = sim.obstacle_grains();
    h5::write(f, "obstacle/position", b.pos.v, {(hsize_t)b.size(), 3});
    auto ob = h5::open_group(f, "obstacle");
    h5::attr(ob, "bump_diameter", 2 * b.radius);
  }

  auto counters = h5::group(f, "counters");
  h5::attr(counters, "outflow_mass", sim.outflow_mass());
  h5::attr(counters, "outflow_mass_fixed", sim.outflow_fixed());
  h5::attr(counters, "outflow_count", sim.outflow_count());
  const auto& r = rng.state();
  h5::write(f, "rng", std::vector<uint64_t>(r.begin(), r.end()), {4});
}

namespace {
// The invariants of a state file (docs/output-format.md), checked on reading so that a tampered or
// damaged file is refused, naming the dataset, instead of being run. Flipped bits in a dataset are
// caught before this, by the Fletcher-32 checksum of every chunk (h5.cpp).
void validate(const State& st, const std::vector<int64_t>& ids, double time, const std::string& path) {
  auto bad = [&](const std::string& where, const std::string& what) { throw InputError(path + ": " + where + ": " + what); };
  const Scene& sc = st.scene;
  const size_t n = st.grains.position.size();
  if (st.step < 0) bad("step", "negative step " + std::to_string(st.step));
  if (time != st.step * sc.integration.dt) bad("time", "the time attribute is not step x dt of the stored scene");
  if (st.stage != "fill" && st.stage != "equilibrate" && st.stage != "sample") bad("stage", "unknown stage '" + st.stage + "'");
  if (st.stage == "fill" && st.outlet_open) bad("outlet_open", "a fill state with the outlet open");
  if (ids.size() != n) bad("grains/id", "holds " + std::to_string(ids.size()) + " ids for " + std::to_string(n) + " grains");
  for (size_t i = 0; i < n; ++i)
    if (ids[i] != (int64_t)i) bad("grains/id", "row " + std::to_string(i) + " holds id " + std::to_string(ids[i]) + " (expected ids 0..N-1 in order)");
  const WallSpan walls = wall_span(silo_surfaces(sc));
  for (size_t i = 0; i < n; ++i) {
    const double d = st.grains.diameter[i];
    if (!(d >= sc.grains.diameter_min && d <= sc.grains.diameter_max))
      bad("grains/diameter", "grain " + std::to_string(i) + " has diameter " + std::to_string(d) + ", outside the scene's [" +
                                 std::to_string(sc.grains.diameter_min) + ", " + std::to_string(sc.grains.diameter_max) + "]");
    const Vec3& x = st.grains.position[i];
    if (!x.allFinite() || x.x() < walls.lo[0] || x.x() > walls.hi[0] || x.z() < walls.lo[2] || x.z() > walls.hi[2] ||
        x.y() < sc.recirculation.exit_y || x.y() > sc.recirculation.top_y)
      bad("grains/position", "grain " + std::to_string(i) + " at (" + std::to_string(x.x()) + ", " + std::to_string(x.y()) +
                                 ", " + std::to_string(x.z()) + ") is not inside the silo's periodic box");
    const std::pair<const char*, const std::vector<Vec3>*> vectors[] = {{"grains/velocity", &st.grains.velocity},
                                                                         {"grains/omega", &st.grains.omega},
                                                                         {"grains/force", &st.grains.force},
                                                                         {"grains/torque", &st.grains.torque}};
    for (const auto& [name, v] : vectors)
      if (!(*v)[i].allFinite()) bad(name, "grain " + std::to_string(i) + " has a non-finite value");
  }
  const int64_t bumps = sc.obstacle ? (int64_t)make_obstacle(*sc.obstacle, sc.silo.thickness).size() : 0;
  for (size_t p = 0; p < st.pairs.size(); ++p) {
    const PairHistory& h = st.pairs[p];
    const std::string row = "row " + std::to_string(p) + " (" + std::to_string(h.lo) + ", " + std::to_string(h.hi) + ")";
    if (h.lo < 0 || h.lo >= (int64_t)n) bad("contacts/pairs", row + ": the lower id is not a grain (0.." + std::to_string(n - 1) + ")");
    if (h.hi <= h.lo) bad("contacts/pairs", row + ": ids must be (lower, higher); a grain cannot touch itself");
    if (h.hi >= (int64_t)n + bumps)
      bad("contacts/pairs", row + ": the higher id is neither a grain nor one of the " + std::to_string(bumps) + " obstacle bumps");
    if (p > 0 && !(st.pairs[p - 1].lo < h.lo || (st.pairs[p - 1].lo == h.lo && st.pairs[p - 1].hi < h.hi)))
      bad("contacts/pairs", row + ": pairs must be sorted and unique (it follows (" + std::to_string(st.pairs[p - 1].lo) + ", " +
                                std::to_string(st.pairs[p - 1].hi) + "))");
    if (!h.shear.allFinite()) bad("contacts/shear", "row " + std::to_string(p) + " has a non-finite value");
  }
  for (const auto& [name, shear] : st.surface_shear) {
    for (size_t i = 0; i < shear.size(); ++i)
      if (!shear[i].allFinite()) bad("surfaces/" + name + "/shear", "grain " + std::to_string(i) + " has a non-finite value");
  }
  const auto& r = st.rng.state();
  if (r[0] == 0 && r[1] == 0 && r[2] == 0 && r[3] == 0) bad("rng", "the all-zero state (xoshiro256** never leaves it)");
}
}  // namespace

State read_state(const std::string& path) {
  auto f = h5::open_file(path);
  if (!h5::has_attr(f, "format") || h5::attr_string(f, "format") != "silo-state")
    throw InputError(path + ": not a silo state file (no format = silo-state attribute)");
  const int64_t v = h5::attr_int(f, "format_version");
  if (v != state_format_version && v != 1)
    throw InputError(path + ": state format version " + std::to_string(v) + ", this solver reads versions 1 and " +
                     std::to_string(state_format_version));
  State st;
  st.scene = Scene::from_yaml(h5::read_string(f, "scene"), path + " (stored scene)");
  st.stage = h5::attr_string(f, "stage");
  st.step = (long)h5::attr_int(f, "step");
  st.outlet_open = h5::attr_int(f, "outlet_open") != 0;
  st.grains.position = unflatten(h5::read_doubles(f, "grains/position"));
  st.grains.velocity = unflatten(h5::read_doubles(f, "grains/velocity"));
  st.grains.omega = unflatten(h5::read_doubles(f, "grains/omega"));
  st.grains.force = unflatten(h5::read_doubles(f, "grains/force"));
  st.grains.torque = unflatten(h5::read_doubles(f, "grains/torque"));
  st.grains.diameter = h5::read_doubles(f, "grains/diameter");
  const size_t n = st.grains.position.size();
  if (st.grains.velocity.size() != n || st.grains.omega.size() != n || st.grains.force.size() != n ||
      st.grains.torque.size() != n || st.grains.diameter.size() != n)
    throw InputError(path + ": grain datasets of unequal length");
  if ((long)n != st.scene.grains.count)
    throw InputError(path + ": holds " + std::to_string(n) + " grains, its scene says " +
                     std::to_string(st.scene.grains.count));
  const auto keys = h5::read_ints(f, "contacts/pairs");
  const auto shear = unflatten(h5::read_doubles(f, "contacts/shear"));
  if (keys.size() != 2 * shear.size()) throw InputError(path + ": contacts/pairs and contacts/shear disagree");
  for (size_t p = 0; p < shear.size(); ++p) st.pairs.push_back({keys[2 * p], keys[2 * p + 1], shear[p]});
  // Version 2: surfaces/<name>/shear for each of the scene's surfaces (surface_names); version 1 kept
  // the five walls' under walls/, the side walls by their old names.
  std::vector<std::pair<std::string, std::string>> names;
  if (v == 1)
    names = {{"walls/front", "front"}, {"walls/rear", "rear"}, {"walls/side_left", "left"}, {"walls/side_right", "right"},
             {"walls/base", "base"}};
  else
    for (const char* name : surface_names) names.emplace_back(std::string("surfaces/") + name, name);
  for (const auto& [group, name] : names) {
    const std::string where = group + "/shear";
    if (h5::exists(f, where)) {
      st.surface_shear[name] = unflatten(h5::read_doubles(f, where));
      if (st.surface_shear[name].size() != n) throw InputError(path + ": " + where + " has the wrong length");
    }
  }
  if (v >= 2 && h5::exists(f, "surfaces"))
    for (const std::string& name : h5::member_names(f, "surfaces"))
      if (!st.surface_shear.count(name)) throw InputError(path + ": surfaces/" + name + ": not a surface of the silo");
  if (v >= 2 && st.scene.obstacle) {
    // Derived data, checked: a state whose bumps are not where this solver puts them (another
    // layout, another version) is refused rather than continued against another obstacle.
    if (!h5::exists(f, "obstacle/position")) throw InputError(path + ": obstacle/position: missing (the scene has an obstacle)");
    // Compared to 1e-9 d, not bit for bit: another libm's sin and cos may differ in the last bit,
    // another layout by a bump's width.
    const FixedGrains made = make_obstacle(*st.scene.obstacle, st.scene.silo.thickness);
    const std::vector<double> stored = h5::read_doubles(f, "obstacle/position");
    bool same = stored.size() == made.pos.v.size();
    for (size_t i = 0; same && i < stored.size(); ++i) same = std::abs(stored[i] - made.pos.v[i]) <= 1e-9;
    if (!same)
      throw InputError(path + ": obstacle/position: the bumps are not where this solver lays out the scene's obstacle "
                       "(a state from another solver version?)");
  }
  auto counters = h5::open_group(f, "counters");
  st.outflow_fixed = h5::attr_int(counters, "outflow_mass_fixed");
  st.outflow_count = h5::attr_int(counters, "outflow_count");
  const auto r = h5::read_uints(f, "rng");
  if (r.size() != 4) throw InputError(path + ": rng must hold 4 integers");
  st.rng.set_state({r[0], r[1], r[2], r[3]});
  validate(st, h5::read_ints(f, "grains/id"), h5::attr_double(f, "time"), path);
  return st;
}

Simulation resume(const Scene& scene, const State& st, const std::string& state_path) {
  const std::string diff = scene.physics_difference(st.scene, true);
  if (!diff.empty())
    throw InputError(state_path + ": state file from another scene (" + scene.source + "): " + diff);
  Simulation sim(scene);
  sim.set_outlet_open(st.outlet_open);
  sim.set_grains(st.grains, st.pairs, st.surface_shear);
  sim.set_step_count(st.step);
  sim.set_outflow(st.outflow_fixed, st.outflow_count);
  return sim;
}

}  // namespace silo
