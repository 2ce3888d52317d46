#include "io/state_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "geometry/obstacle.hpp"
#include "io/h5.hpp"
#include "io/state_versions.hpp"

namespace silo {

namespace {
std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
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
  if (!s.reference.empty()) h5::write(f, "grains/reference_position", flatten(s.reference), {n, 3});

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
  // Last: it covers every attribute above (read back from the file, as a reader will) and the scene.
  h5::attr(f, "attribute_checksum", attribute_checksum(f));
}

namespace {
// FNV-1a, 64 bits: a reader in any language reproduces it in a few lines (docs/output-format.md).
struct Fnv1a {
  uint64_t h = 0xcbf29ce484222325ull;
  void bytes(const void* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(p)[i]) * 0x100000001b3ull;
  }
  // One entry: its name, then its value, each as a little-endian uint64 length and the bytes.
  void entry(const std::string& name, const void* value, size_t n) {
    for (const auto& [p, len] : {std::pair<const void*, size_t>{name.data(), name.size()}, {value, n}}) {
      const uint64_t l = len;
      bytes(&l, 8);
      bytes(p, len);
    }
  }
};

// The attributes the checksum covers, in its order: (object, attribute, type).
enum class Kind { text, integer, real };
struct Covered {
  const char* object;
  const char* name;
  Kind kind;
};
constexpr Covered covered_attributes[] = {
    {"/", "format", Kind::text},          {"/", "format_version", Kind::integer},
    {"/", "stage", Kind::text},           {"/", "step", Kind::integer},
    {"/", "time", Kind::real},            {"/", "solver_version", Kind::text},
    {"/", "outlet_open", Kind::integer},  {"counters", "outflow_mass", Kind::real},
    {"counters", "outflow_mass_fixed", Kind::integer}, {"counters", "outflow_count", Kind::integer},
    {"obstacle", "bump_diameter", Kind::real},  // where the state has an obstacle
};
}  // namespace

std::string attribute_checksum(hid_t f) {
  static_assert(sizeof(double) == 8 && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the checksum hashes little-endian values");
  Fnv1a d;
  for (const Covered& c : covered_attributes) {
    const std::string object = c.object;
    if (object != "/" && !h5::exists(f, object)) continue;
    h5::Handle g = h5::open_group(f, object);
    const std::string name = object == "/" ? c.name : object + "/" + c.name;
    if (c.kind == Kind::text) {
      const std::string v = h5::attr_string(g, c.name);
      d.entry(name, v.data(), v.size());
    } else if (c.kind == Kind::integer) {
      const int64_t v = h5::attr_int(g, c.name);
      d.entry(name, &v, 8);
    } else {
      const double v = h5::attr_double(g, c.name);
      d.entry(name, &v, 8);
    }
  }
  const std::string scene = h5::read_string(f, "scene");
  d.entry("scene", scene.data(), scene.size());
  char hex[40];
  std::snprintf(hex, sizeof hex, "fnv1a64:%016llx", (unsigned long long)d.h);
  return hex;
}

namespace {
// No two grains overlap by more than integration.max_overlap: the solver stops a run before that, so
// such a state is not one it wrote, and two grains at one position would have no contact normal (the
// run ended in a non-finite position). Pairs found by a sweep along x (the walls' axis), y periodic.
void check_overlaps(const State& st, const std::string& path) {
  const Scene& sc = st.scene;
  const auto& x = st.grains.position;
  const auto& d = st.grains.diameter;
  std::vector<size_t> order(x.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[a].x() < x[b].x() || (x[a].x() == x[b].x() && a < b); });
  const double period = sc.recirculation.height();
  for (size_t a = 0; a < order.size(); ++a)
    for (size_t b = a + 1; b < order.size() && x[order[b]].x() - x[order[a]].x() < sc.grains.diameter_max; ++b) {
      const size_t i = std::min(order[a], order[b]), j = std::max(order[a], order[b]);
      Vec3 r = x[i] - x[j];
      r.y() -= period * std::round(r.y() / period);
      const double distance = r.norm(), overlap = 0.5 * (d[i] + d[j]) - distance;
      if (!(overlap > sc.integration.max_overlap)) continue;
      std::ostringstream m;
      m << path << ": grains/position: grains " << i << " and " << j;
      if (distance == 0)
        m << " are coincident (both at (" << x[i].x() << ", " << x[i].y() << ", " << x[i].z()
          << ")): two grains cannot be at one position";
      else
        m << " overlap by " << overlap << ", more than integration.max_overlap = " << sc.integration.max_overlap
          << " (the solver stops a run before that: not a state it wrote)";
      throw InputError(m.str());
    }
}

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
    if (!st.grains.reference.empty() && !st.grains.reference[i].allFinite())
      bad("grains/reference_position", "grain " + std::to_string(i) + " has a non-finite value");
  }
  check_overlaps(st, path);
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

namespace {
// The version a state's layout shows, whatever its format_version attribute says: the checksum
// attribute is version 3's, surfaces/ and obstacle/ version 2's (and 3's), walls/ version 1's. A
// state with no history and no obstacle is laid out alike in versions 1 and 2 (0: either).
int layout_version(hid_t f, const std::string& path, std::string& evidence) {
  const bool walls = h5::exists(f, "walls"), surfaces = h5::exists(f, "surfaces"), obstacle = h5::exists(f, "obstacle");
  const bool checksum = h5::has_attr(f, "attribute_checksum");
  if (walls && (surfaces || obstacle || checksum))
    throw InputError(path + ": walls: version 1's wall histories beside version " + (checksum ? "3" : "2") + "'s " +
                     (checksum ? "attribute_checksum" : surfaces ? "surfaces/" : "obstacle/") +
                     " (a state is one version, read whole by its reader)");
  if (checksum) return evidence = "it has attribute_checksum", 3;
  if (surfaces || obstacle) return evidence = std::string("it has ") + (surfaces ? "surfaces/" : "obstacle/"), 2;
  if (walls) return evidence = "it has walls/", 1;
  return 0;
}

// Every history the stored scene calls for is in the file (one per frictional surface), and no other:
// a history is never dropped unread nor run as zero. Where a version kept them: state_versions.hpp.
SurfaceHistories read_surface_histories(hid_t f, const Scene& sc, int64_t version, size_t n, const std::string& path) {
  const std::string group = history_group(version);
  auto stored_name = [&](const std::string& surface) { return stored_surface_name(version, surface); };
  SurfaceHistories out;
  for (const SurfaceSpec& sp : sc.surfaces) {
    const std::string where = group + "/" + stored_name(sp.name) + "/shear";
    const bool kept = frictional(sp.law), there = h5::exists(f, where);
    if (kept && !there)
      throw InputError(path + ": " + where + ": missing (the stored scene's " + sp.name + " surface is frictional, mu = " +
                       number_text(sp.law.get("mu")) + ", so the state must carry its tangential history)");
    if (!kept && there)
      throw InputError(path + ": " + where + ": a history for the frictionless " + sp.name +
                       " surface (mu = 0), which keeps none (the state does not belong to its stored scene)");
    if (!kept) continue;
    out[sp.name] = unflatten(h5::read_doubles(f, where));
    if (out[sp.name].size() != n)
      throw InputError(path + ": " + where + ": has the wrong length (" + std::to_string(out[sp.name].size()) +
                       " rows for " + std::to_string(n) + " grains)");
  }
  if (h5::exists(f, group))
    for (const std::string& name : h5::member_names(f, group)) {
      bool known = false;
      for (const SurfaceSpec& sp : sc.surfaces) known = known || stored_name(sp.name) == name;
      if (!known) throw InputError(path + ": " + group + "/" + name + ": not a surface of the silo");
    }
  return out;
}
}  // namespace

State read_state(const std::string& path) {
  auto f = h5::open_file(path);
  if (!h5::has_attr(f, "format") || h5::attr_string(f, "format") != "silo-state")
    throw InputError(path + ": not a silo state file (no format = silo-state attribute)");
  const int64_t v = h5::attr_int(f, "format_version");
  if (v < 1 || v > state_format_version)
    throw InputError(path + ": state format version " + std::to_string(v) + ", this solver reads versions 1 to " +
                     std::to_string(state_format_version));
  std::string evidence;
  const int layout = layout_version(f, path, evidence);
  if (layout != 0 ? layout != v : v == 3)
    throw InputError(path + ": format_version: the attribute says version " + std::to_string(v) + ", the layout is version " +
                     (layout != 0 ? std::to_string(layout) + "'s (" + evidence + ")"
                                  : std::string("1's or 2's (no attribute_checksum, which version 3 always has)")) +
                     "; refused rather than read by the wrong reader");
  if (v >= 3 && h5::attr_string(f, "attribute_checksum") != attribute_checksum(f))
    throw InputError(path + ": attribute_checksum: the attributes (step, time, stage, outlet_open, counters/...) or the "
                     "stored scene differ from what was written (edited after the solver wrote it?)");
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
  // Optional (written since 25 December 2026): without it, a continued run builds its lists anew.
  if (h5::exists(f, "grains/reference_position"))
    st.grains.reference = unflatten(h5::read_doubles(f, "grains/reference_position"));
  const size_t n = st.grains.position.size();
  if (st.grains.velocity.size() != n || st.grains.omega.size() != n || st.grains.force.size() != n ||
      st.grains.torque.size() != n || st.grains.diameter.size() != n ||
      (!st.grains.reference.empty() && st.grains.reference.size() != n))
    throw InputError(path + ": grain datasets of unequal length");
  if ((long)n != st.scene.grains.count)
    throw InputError(path + ": holds " + std::to_string(n) + " grains, its scene says " +
                     std::to_string(st.scene.grains.count));
  const auto keys = h5::read_ints(f, "contacts/pairs");
  const auto shear = unflatten(h5::read_doubles(f, "contacts/shear"));
  if (keys.size() != 2 * shear.size()) throw InputError(path + ": contacts/pairs and contacts/shear disagree");
  for (size_t p = 0; p < shear.size(); ++p) st.pairs.push_back({keys[2 * p], keys[2 * p + 1], shear[p]});
  st.surface_shear = read_surface_histories(f, st.scene, v, n, path);
  if (v >= 2 && !st.scene.obstacle && h5::exists(f, "obstacle"))
    throw InputError(path + ": obstacle: bumps in a state whose stored scene has no obstacle");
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
