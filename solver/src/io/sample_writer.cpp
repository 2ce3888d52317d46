#include "io/sample_writer.hpp"

#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "io/h5.hpp"
#include "geometry/obstacle.hpp"

namespace silo {

SampleWriter::SampleWriter(const Simulation& sim, long snapshot_every)
    : snapshot_every_(snapshot_every),
      margin_(sim.scene().sample.exit_margin),
      half_height_(sim.scene().sample.exit_half_height),
      start_step_(sim.step_count()),
      start_time_(sim.time()),
      start_mass_(sim.outflow_mass()),
      start_count_(sim.outflow_count()) {}

void SampleWriter::record(const Simulation& sim) {
  const Grains& g = sim.grains();
  const double half_x = 0.5 * sim.scene().silo.aperture + margin_;
  std::vector<Row> rows;
  for (size_t k = 0; k < g.size(); ++k)
    if (std::abs(g.pos.x(k)) <= half_x && std::abs(g.pos.y(k)) <= half_height_)
      rows.push_back({g.id[k], g.pos.x(k), g.pos.y(k), g.pos.z(k), g.vel.x(k), g.vel.y(k), g.vel.z(k), 2 * g.radius[k]});
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.id < b.id; });
  count_.push_back((int64_t)rows.size());
  rows_.push_back(std::move(rows));
  step_.push_back(sim.step_count());
  time_.push_back(sim.time());
  outflow_mass_.push_back(sim.outflow_mass());
  outflow_count_.push_back(sim.outflow_count());
  kinetic_.push_back(sim.kinetic_energy());
  contacts_.push_back(sim.contact_count());
  overlap_.push_back(sim.max_overlap());
  if (snapshot_every_ > 0 && (long)rows_.size() % snapshot_every_ == 0) {
    snap_step_.push_back(sim.step_count());
    snap_time_.push_back(sim.time());
    for (size_t id = 0; id < g.size(); ++id) {
      const uint32_t k = sim.index_of((int64_t)id);
      snap_pos_.insert(snap_pos_.end(), {g.pos.x(k), g.pos.y(k), g.pos.z(k)});
      snap_vel_.insert(snap_vel_.end(), {g.vel.x(k), g.vel.y(k), g.vel.z(k)});
      snap_omega_.insert(snap_omega_.end(), {g.omega.x(k), g.omega.y(k), g.omega.z(k)});
      snap_force_.insert(snap_force_.end(), {g.force.x(k), g.force.y(k), g.force.z(k)});
    }
    Simulation::ContactSnapshot c = sim.contact_snapshot();
    snap_count_.insert(snap_count_.end(), c.count.begin(), c.count.end());
    snap_pairs_.push_back(std::move(c.pairs));
    snap_normal_.push_back(std::move(c.normal_force));
  }
}

namespace {
// Units (H5MD units module 1.0, docs/output-format.md): the scene's reduced units. Symbols: d the mean
// grain diameter, tau = sqrt(d/g), rho the grains' density (mass unit rho d^3).
constexpr const char* kUnitSystem = "silo-reduced";
constexpr const char* kLength = "d";
constexpr const char* kTime = "tau";
constexpr const char* kVelocity = "d tau-1";
constexpr const char* kAngularVelocity = "tau-1";
constexpr const char* kForce = "rho d+4 tau-2";
constexpr const char* kMass = "rho d+3";
constexpr const char* kEnergy = "rho d+5 tau-2";

void unit(hid_t obj, const std::string& name, const char* u) {
  h5::Handle ds(H5Dopen2(obj, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds.id() < 0) throw RunError("internal: no dataset " + name + " to give a unit");
  h5::attr_vlstring(ds, "unit", u);
}

// An H5MD time-dependent element's group with its step and time; the caller writes its value.
h5::Handle element(hid_t parent, const std::string& name, const std::vector<int64_t>& step,
                   const std::vector<double>& time) {
  auto g = h5::group(parent, name);
  h5::write(g, "step", step, {(hsize_t)step.size()});
  h5::write(g, "time", time, {(hsize_t)time.size()});
  unit(g, "time", kTime);
  return g;
}

// H5MD time series: group/step, group/time, group/value; `u` is the unit of value (nullptr: none).
template <class T>
void series(hid_t parent, const std::string& name, const std::vector<int64_t>& step, const std::vector<double>& time,
            const std::vector<T>& value, std::vector<hsize_t> value_dims, const char* u) {
  auto g = element(parent, name, step, time);
  h5::write(g, "value", value, value_dims);
  if (u) unit(g, "value", u);
}

// The box every particles subgroup must hold (H5MD 1.1, "Simulation box"): a cuboid, walls across x
// and z (boundary none, the edges there the wall distances), periodic along y (the recirculation).
// With a time-dependent position the edges are a time-dependent element too, its step and time hard
// links to those of position (as the spec requires of a box that has them); MDAnalysis' reader, for
// one, opens only that form. Without one (the obstacle) they are a plain dataset [3].
void box(hid_t group, const Scene& sc, hsize_t frames, bool time_dependent) {
  auto b = h5::group(group, "box");
  h5::attr(b, "dimension", (int64_t)3);
  h5::attr(b, "boundary", std::vector<std::string>{"none", "periodic", "none"});
  const std::vector<double> e{sc.silo.width, sc.recirculation.height(), sc.silo.thickness};
  if (!time_dependent) {
    h5::write(b, "edges", e, {3});
    unit(b, "edges", kLength);
    return;
  }
  auto edges = h5::group(b, "edges");
  h5::hard_link(group, "position/step", "box/edges/step");
  h5::hard_link(group, "position/time", "box/edges/time");
  std::vector<double> v;
  v.reserve(3 * frames);
  for (hsize_t k = 0; k < frames; ++k) v.insert(v.end(), e.begin(), e.end());
  h5::write(edges, "value", v, {frames, 3});
  unit(edges, "value", kLength);
}

// h5md/author/name: the person responsible, from the environment (H5MD_AUTHOR, else the full name
// of the user's passwd entry, else the login name).
std::string author_name() {
  if (const char* a = std::getenv("H5MD_AUTHOR"); a && *a) return a;
  struct passwd pw {};
  struct passwd* found = nullptr;
  std::vector<char> buf(1 << 14);
  if (getpwuid_r(getuid(), &pw, buf.data(), buf.size(), &found) == 0 && found) {
    std::string gecos = pw.pw_gecos ? pw.pw_gecos : "";
    gecos = gecos.substr(0, gecos.find(','));
    if (!gecos.empty()) return gecos;
    if (pw.pw_name && *pw.pw_name) return pw.pw_name;
  }
  return "unknown";
}
}  // namespace

void SampleWriter::write(hid_t f, const Simulation& sim) const {
  const Scene& sc = sim.scene();
  const hsize_t F = step_.size();
  hsize_t C = 1;
  for (auto c : count_) C = std::max<hsize_t>(C, (hsize_t)c);

  {
    auto h = h5::group(f, "h5md");
    h5::attr(h, "version", std::vector<int64_t>{1, 1});
    auto c = h5::group(h, "creator");
    h5::attr(c, "name", std::string("silo"));
    h5::attr(c, "version", std::string(SILO_VERSION));
    auto a = h5::group(h, "author");
    h5::attr(a, "name", author_name());
    if (const char* mail = std::getenv("H5MD_EMAIL"); mail && *mail) h5::attr(a, "email", std::string(mail));
    auto u = h5::group(h, "modules/units");
    h5::attr(u, "version", std::vector<int64_t>{1, 0});
    h5::attr_vlstring(u, "system", kUnitSystem);
    h5::attr(u, "symbols", std::vector<std::string>{"d: mean grain diameter", "tau: sqrt(d/g), g the gravity",
                                                    "rho: grain density (mass unit rho d+3)"});
  }
  {
    auto exit = h5::group(f, "particles/exit");
    const double nan = std::nan("");
    std::vector<double> pos(F * C * 3, nan), vel(F * C * 3, nan), dia(F * C, nan);
    std::vector<int64_t> ids(F * C, -1);
    for (hsize_t fr = 0; fr < F; ++fr)
      for (hsize_t r = 0; r < rows_[fr].size(); ++r) {
        const Row& w = rows_[fr][r];
        const hsize_t o = fr * C + r;
        pos[3 * o] = w.x, pos[3 * o + 1] = w.y, pos[3 * o + 2] = w.z;
        vel[3 * o] = w.vx, vel[3 * o + 1] = w.vy, vel[3 * o + 2] = w.vz;
        dia[o] = w.d;
        ids[o] = w.id;
      }
    series(exit, "position", step_, time_, pos, {F, C, 3}, kLength);
    series(exit, "velocity", step_, time_, vel, {F, C, 3}, kVelocity);
    series(exit, "diameter", step_, time_, dia, {F, C}, kLength);
    // id/value's HDF5 fill value is -1, the marker of an empty slot (H5MD 1.1, `id`)
    h5::write_filled(element(exit, "id", step_, time_), "value", ids, {F, C}, -1);
    box(exit, sc, F, true);
  }
  if (!snap_step_.empty()) {
    auto all = h5::group(f, "particles/all");
    const hsize_t S = snap_step_.size(), N = sim.grain_count();
    series(all, "position", snap_step_, snap_time_, snap_pos_, {S, N, 3}, kLength);
    series(all, "velocity", snap_step_, snap_time_, snap_vel_, {S, N, 3}, kVelocity);
    series(all, "angular_velocity", snap_step_, snap_time_, snap_omega_, {S, N, 3}, kAngularVelocity);
    // The force of the step's last evaluation, gravity included; a grain at rest has none.
    series(all, "force", snap_step_, snap_time_, snap_force_, {S, N, 3}, kForce);
    series(all, "contact_count", snap_step_, snap_time_, snap_count_, {S, N}, nullptr);
    std::vector<double> d(N);
    for (hsize_t id = 0; id < N; ++id) d[id] = 2 * sim.grains().radius[sim.index_of((int64_t)id)];
    h5::write(all, "diameter", d, {N});
    unit(all, "diameter", kLength);
    box(all, sc, S, true);
  }
  if (!snap_step_.empty()) {
    // The contact network (H5MD 1.1 connectivity, a time-dependent list of pairs padded with -1) and
    // each pair's normal force in the same rows (padded with NaN), for force-chain pictures.
    const hsize_t S = snap_step_.size();
    hsize_t M = 1;
    for (const auto& p : snap_pairs_) M = std::max<hsize_t>(M, p.size() / 2);
    std::vector<int64_t> pairs(S * M * 2, -1);
    std::vector<double> normal(S * M, std::nan(""));
    for (hsize_t s = 0; s < S; ++s) {
      std::copy(snap_pairs_[s].begin(), snap_pairs_[s].end(), pairs.begin() + s * M * 2);
      std::copy(snap_normal_[s].begin(), snap_normal_[s].end(), normal.begin() + s * M);
    }
    auto net = element(h5::group(f, "connectivity"), "contacts", snap_step_, snap_time_);
    h5::write_filled(net, "value", pairs, {S, M, 2}, -1);
    h5::attr_object_ref(net, "particles_group", f, "/particles/all");
    series(h5::group(f, "observables"), "contact_normal_force", snap_step_, snap_time_, normal, {S, M}, kForce);
  }
  if (sim.effects().obstacle) {
    auto ob = h5::group(f, "particles/obstacle");
    const auto& b = sim.obstacle_grains();
    std::vector<double> p;
    for (size_t i = 0; i < b.size(); ++i) p.insert(p.end(), {b.pos.x(i), b.pos.y(i), b.pos.z(i)});
    h5::write(ob, "position", p, {(hsize_t)b.size(), 3});
    unit(ob, "position", kLength);
    h5::write(ob, "diameter", std::vector<double>(b.size(), 2 * b.radius), {(hsize_t)b.size()});
    unit(ob, "diameter", kLength);
    box(ob, sc, 0, false);
  }
  {
    auto obs = h5::group(f, "observables");
    series(obs, "exit_count", step_, time_, count_, {F}, nullptr);
    series(obs, "outflow_mass", step_, time_, outflow_mass_, {F}, kMass);
    {
      auto om = h5::open_group(obs, "outflow_mass");
      h5::attr(om, "start_step", (int64_t)start_step_);
      h5::attr(om, "start_time", start_time_);
      h5::attr(om, "start_value", start_mass_);
    }
    series(obs, "outflow_count", step_, time_, outflow_count_, {F}, nullptr);
    {
      auto oc = h5::open_group(obs, "outflow_count");
      h5::attr(oc, "start_step", (int64_t)start_step_);
      h5::attr(oc, "start_time", start_time_);
      h5::attr(oc, "start_value", start_count_);
    }
    series(obs, "kinetic_energy", step_, time_, kinetic_, {F}, kEnergy);
    series(obs, "contacts", step_, time_, contacts_, {F}, nullptr);
    series(obs, "max_overlap", step_, time_, overlap_, {F}, kLength);
  }
  {
    auto p = h5::group(f, "parameters");
    const double nan = std::nan("");
    h5::attr(p, "solver_version", std::string(SILO_VERSION));
    h5::attr(p, "scene_name", sc.name);
    h5::attr(p, "width", sc.silo.width);
    h5::attr(p, "thickness", sc.silo.thickness);
    h5::attr(p, "aperture", sc.silo.aperture);
    h5::attr(p, "density", sc.grains.density);
    h5::attr(p, "exit_y", sc.recirculation.exit_y);
    h5::attr(p, "top_y", sc.recirculation.top_y);
    h5::attr(p, "dt", sc.integration.dt);
    h5::attr(p, "exit_margin", sc.sample.exit_margin);
    h5::attr(p, "exit_half_height", sc.sample.exit_half_height);
    h5::attr(p, "obstacle_h_o", sc.obstacle ? sc.obstacle->h_o : nan);
    h5::attr(p, "obstacle_diameter", sc.obstacle ? sc.obstacle->diameter : nan);
    h5::attr(p, "obstacle_centre_y", sc.obstacle ? sc.obstacle->centre_y() : nan);
    h5::attr(p, "obstacle_shape", sc.obstacle ? shape_name(sc.obstacle->shape) : std::string("none"));
    h5::attr(p, "obstacle_rotation", sc.obstacle ? sc.obstacle->rotation : nan);
    h5::attr(p, "obstacle_height", sc.obstacle && shape_has_height(sc.obstacle->shape) ? sc.obstacle->height : nan);
    for (const SurfaceSpec& sp : sc.surfaces) h5::attr(p, "mu_" + sp.name, sp.law.get("mu"));
    h5::attr(p, "grain_count", (int64_t)sim.grain_count());
    h5::write_string(p, "scene", sc.text);
  }
}

}  // namespace silo
