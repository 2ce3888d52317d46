#include "core/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <optional>
#include <cmath>
#include <sstream>

#include "core/settings.hpp"
#include "geometry/obstacle.hpp"

namespace silo {

std::string Effects::describe() const {
  std::ostringstream s;
  auto onoff = [](bool b) { return b ? "frictional" : "frictionless (normal-only, no history)"; };
  s << "grain-grain " << onoff(grain_friction) << "; obstacle "
    << (obstacle ? onoff(obstacle_friction) : "absent (no obstacle grains in the neighbour search)")
    << "; surfaces:";
  for (size_t k = 0; k < surface_names.size(); ++k)
    s << " " << surface_names[k] << " " << (surface_friction[k] ? "frictional" : "frictionless")
      << (surface_moving[k] ? " vibrating" : "");
  s << "; rotation " << (rotation ? "integrated" : "not integrated (no friction anywhere)");
  return s.str();
}

bool fold_silo_walls() { return core_settings().fold_silo_walls; }
void set_fold_silo_walls(bool on) { core_settings().fold_silo_walls = on; }
bool adaptive_threads() { return core_settings().adaptive_threads; }
void set_adaptive_threads(bool on) { core_settings().adaptive_threads = on; }

std::string Simulation::thread_use() const {
  const long serial = governor_.serial_steps(), parallel = governor_.parallel_steps();
  if (!parallel_ || serial + parallel == 0 || !governor_.adaptive()) return threading();
  std::ostringstream m;
  m.precision(3);
  m << governor_.all_threads() << " threads for " << 100.0 * parallel / double(serial + parallel) << " % of the steps, 1 for "
    << 100.0 * serial / double(serial + parallel) << " %";
  if (serial > parallel) m << " (the cores are busy with other work: one thread was faster)";
  return m.str();
}

int threads_for(long grains) { return grains >= parallel_threshold() ? omp_get_max_threads() : 1; }

std::string Simulation::threading() const {
  const int asked = omp_get_max_threads(), used = threads_for((long)g_.size());
  std::string s = std::to_string(used) + (used == 1 ? " thread" : " threads");
  if (used < asked)
    s += " (serial: " + std::to_string(g_.size()) + " grains are fewer than the " +
         std::to_string(parallel_threshold()) + " that pay for " + std::to_string(asked) + " threads)";
  return s;
}

Simulation::Simulation(const Scene& scene, double top_y) : scene_(scene) {
  scene_.check_time_step();
  surfaces_ = silo_surfaces(scene_);
  effects_.grain_friction = frictional(scene_.contact);
  effects_.obstacle = scene_.obstacle.has_value();
  effects_.obstacle_friction = effects_.obstacle && frictional(scene_.obstacle->law);
  for (const Surface& s : surfaces_) {
    effects_.surface_names.push_back(s.name);
    effects_.surface_friction.push_back(frictional(s.law));
    effects_.surface_moving.push_back(s.motion.moving());
  }
  effects_.rotation = effects_.grain_friction || effects_.obstacle_friction ||
                      std::any_of(effects_.surface_friction.begin(), effects_.surface_friction.end(), [](bool b) { return b; });
  const double cutoff = scene_.grains.diameter_max + scene_.integration.skin;
  const double half_w = 0.5 * scene_.silo.width;
  grid_ = CellGrid(-half_w, half_w, scene_.recirculation.exit_y, top_y, cutoff);
  if (effects_.obstacle) {
    bumps_ = make_obstacle(*scene_.obstacle, scene_.silo.thickness);
    nl_.bin_fixed(grid_, bumps_);
  }
  assemble();
}

void Simulation::set_grains(const GrainState& s, const std::vector<PairHistory>& pairs,
                            const SurfaceHistories& surface_shear) {
  const size_t n = s.position.size();
  if (s.velocity.size() != n || s.omega.size() != n || s.diameter.size() != n ||
      (!s.reference.empty() && s.reference.size() != n))
    throw InputError("grain arrays of unequal length");
  g_ = Grains();
  g_.id.resize(n);
  g_.pos.resize(n);
  g_.vel.resize(n);
  g_.omega.resize(n);
  g_.force.resize(n);
  g_.torque.resize(n);
  g_.radius.resize(n);
  g_.mass.resize(n);
  g_.inv_mass.resize(n);
  g_.inv_inertia.resize(n);
  const bool from_reference = !s.reference.empty();
  for (size_t i = 0; i < n; ++i) {
    g_.id[i] = (int64_t)i;
    g_.pos.set(i, from_reference ? s.reference[i] : s.position[i]);
    g_.vel.set(i, s.velocity[i]);
    g_.omega.set(i, s.omega[i]);
    g_.radius[i] = 0.5 * s.diameter[i];
    g_.mass[i] = grain_mass(s.diameter[i], scene_.grains.density);
    g_.inv_mass[i] = 1.0 / g_.mass[i];
    g_.inv_inertia[i] = 1.0 / (0.4 * g_.mass[i] * g_.radius[i] * g_.radius[i]);  // solid sphere, (2/5) m r^2
  }
  index_of_id_.resize(n);
  for (size_t i = 0; i < n; ++i) index_of_id_[i] = (uint32_t)i;
  parallel_ = (long)n >= parallel_threshold();
  governor_.reset(omp_get_max_threads(), adaptive_threads());
  for (const auto& [name, shear] : surface_shear) {
    const auto& names = effects_.surface_names;
    if (std::find(names.begin(), names.end(), name) == names.end())
      throw InputError("a tangential history for surface '" + name + "', which the scene does not have");
    if (shear.size() != n) throw InputError("the history for surface '" + name + "' does not have one row per grain");
  }
  surface_shear_.assign(surfaces_.size(), VecArray());
  for (size_t w = 0; w < surfaces_.size(); ++w) {
    if (!effects_.surface_friction[w]) continue;
    surface_shear_[w].resize(n);
    auto it = surface_shear.find(surfaces_[w].name);
    if (it != surface_shear.end())
      for (size_t i = 0; i < n; ++i) surface_shear_[w].set(i, it->second[i]);
  }
  pending_ = pairs;
  std::sort(pending_.begin(), pending_.end(),
            [](const PairHistory& a, const PairHistory& b) { return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi; });
  pair_shear_ = VecArray();
  fixed_shear_ = VecArray();
  nl_.pair_i.clear();
  nl_.fixed_start.clear();
  need_rebuild_ = true;
  // Sorted and listed where the grains were at the last build (reference_), then moved on. The next
  // step's drift is measured from there, so it rebuilds where the run that did not stop did (and at
  // once where a grain is already beyond the criterion: another skin, say).
  rebuild();
  if (from_reference)
    for (size_t i = 0; i < n; ++i) g_.pos.set(index_of_id_[i], s.position[i]);
  if (!s.force.empty()) {
    // Continuing a run: the forces of the last step are part of the state (velocity Verlet).
    for (size_t i = 0; i < n; ++i) {
      uint32_t k = index_of_id_[i];
      g_.force.set(k, s.force[i]);
      g_.torque.set(k, s.torque[i]);
    }
  } else {
    if (from_reference) rebuild();  // the forces of these positions need lists of these positions
    compute_forces();
  }
}

Simulation::GrainState Simulation::grains_by_id() const {
  GrainState s;
  const size_t n = g_.size();
  for (size_t id = 0; id < n; ++id) {
    uint32_t k = index_of_id_[id];
    s.position.push_back(g_.pos.get(k));
    s.velocity.push_back(g_.vel.get(k));
    s.omega.push_back(g_.omega.get(k));
    s.force.push_back(g_.force.get(k));
    s.torque.push_back(g_.torque.get(k));
    s.diameter.push_back(2 * g_.radius[k]);
    if (!reference_.empty()) s.reference.push_back(reference_.get(k));
  }
  return s;
}

std::vector<PairHistory> Simulation::pair_histories() const {
  if (!pending_.empty()) return pending_;
  std::vector<PairHistory> out;
  auto nonzero = [](const VecArray& a, size_t p) { return a.x(p) != 0 || a.y(p) != 0 || a.z(p) != 0; };
  if (!pair_shear_.empty())
    for (size_t p = 0; p < nl_.pair_i.size(); ++p)
      if (nonzero(pair_shear_, p)) out.push_back({g_.id[nl_.pair_i[p]], g_.id[nl_.pair_j[p]], pair_shear_.get(p)});
  if (!fixed_shear_.empty()) {
    const int64_t n = (int64_t)g_.size();
    for (size_t k = 0; k < g_.size(); ++k)
      for (uint32_t e = nl_.fixed_start[k]; e < nl_.fixed_start[k + 1]; ++e)
        if (nonzero(fixed_shear_, e)) out.push_back({g_.id[k], n + nl_.fixed_bump[e], fixed_shear_.get(e)});
  }
  std::sort(out.begin(), out.end(),
            [](const PairHistory& a, const PairHistory& b) { return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi; });
  return out;
}

SurfaceHistories Simulation::surface_histories() const {
  SurfaceHistories out;
  for (size_t w = 0; w < surfaces_.size(); ++w) {
    if (surface_shear_[w].empty()) continue;
    auto& h = out[surfaces_[w].name];
    for (size_t id = 0; id < g_.size(); ++id) h.push_back(surface_shear_[w].get(index_of_id_[id]));
  }
  return out;
}

Simulation::HistoryIndex Simulation::history_index() const {
  HistoryIndex idx;
  const size_t n = g_.size();
  idx.start.assign(n + 1, 0);
  if (!pending_.empty()) {
    // From a state file: sorted by (lo, hi) already.
    for (const PairHistory& h : pending_) ++idx.start[h.lo + 1];
    for (size_t i = 0; i < n; ++i) idx.start[i + 1] += idx.start[i];
    for (const PairHistory& h : pending_) idx.hi.push_back(h.hi), idx.shear.push_back(h.shear);
    return idx;
  }
  const bool pairs = !pair_shear_.empty(), fixed = !fixed_shear_.empty();
  if (!pairs && !fixed) return idx;
  auto nonzero = [](const VecArray& a, size_t p) { return a.x(p) != 0 || a.y(p) != 0 || a.z(p) != 0; };
  // Grain k's own pairs (partners of higher id, in id order), then its bumps (ids n + bump, by index):
  // a bucket already sorted by the higher id. A count, a prefix sum over ids, a fill.
  auto scan = [&](size_t k, auto&& emit) {
    if (pairs)
      for (uint32_t e = nl_.higher[k]; e < nl_.start[k + 1]; ++e)
        if (nonzero(pair_shear_, nl_.entry_pair[e])) emit(g_.id[nl_.partner[e]], pair_shear_.get(nl_.entry_pair[e]));
    if (fixed)
      for (uint32_t e = nl_.fixed_start[k]; e < nl_.fixed_start[k + 1]; ++e)
        if (nonzero(fixed_shear_, e)) emit((int64_t)n + nl_.fixed_bump[e], fixed_shear_.get(e));
  };
#pragma omp parallel for schedule(static) if (parallel_)
  for (long k = 0; k < (long)n; ++k) {
    uint32_t c = 0;
    scan(k, [&](int64_t, const Vec3&) { ++c; });
    idx.start[g_.id[k] + 1] = c;
  }
  for (size_t i = 0; i < n; ++i) idx.start[i + 1] += idx.start[i];
  idx.hi.resize(idx.start[n]);
  idx.shear.resize(idx.start[n]);
#pragma omp parallel for schedule(static) if (parallel_)
  for (long k = 0; k < (long)n; ++k) {
    uint32_t e = idx.start[g_.id[k]];
    scan(k, [&](int64_t hi, const Vec3& s) { idx.hi[e] = hi, idx.shear[e] = s, ++e; });
  }
  return idx;
}

void Simulation::refresh_centres() {
  centre_radius_.resize(4 * g_.size());
  for (size_t k = 0; k < g_.size(); ++k) {
    double* c = &centre_radius_[4 * k];
    c[0] = g_.pos.x(k), c[1] = g_.pos.y(k), c[2] = g_.pos.z(k), c[3] = g_.radius[k];
  }
}

void Simulation::rebuild() {
  // Keep the histories of the old lists, keyed by id pair, to hand to the new ones.
  const HistoryIndex keep = history_index();
  pending_.clear();

  std::vector<uint32_t> order;
  nl_.sort_order(grid_, g_, index_of_id_, order);
  std::vector<double> sd;
  std::vector<int64_t> si;
  permute(g_.id, order, si);
  for (VecArray* v : {&g_.pos, &g_.vel, &g_.omega, &g_.force, &g_.torque}) permute(*v, order, sd);
  for (auto* v : {&g_.radius, &g_.mass, &g_.inv_mass, &g_.inv_inertia}) permute(*v, order, sd);
  for (auto& w : surface_shear_) permute(w, order, sd);
  for (size_t k = 0; k < g_.size(); ++k) index_of_id_[g_.id[k]] = (uint32_t)k;

  const double skin = scene_.integration.skin;
  nl_.build(grid_, g_, skin);
  // The carry: every new contact looks up its old history, each independently (threads).
  const long np = (long)nl_.pair_i.size();
  pair_force_.resize(np);
  pair_nxft_.resize(np);
  if (pair_sum_force_.size() != g_.size()) pair_sum_force_.resize(g_.size()), pair_sum_torque_.resize(g_.size());
  pair_answered_.clear();  // the pair pass clears every slot apart once
  if (effects_.grain_friction) {
    pair_shear_.resize(np);
    if (!keep.empty()) {
#pragma omp parallel for schedule(static) if (parallel_)
      for (long p = 0; p < np; ++p)
        if (const Vec3* h = keep.find(g_.id[nl_.pair_i[p]], g_.id[nl_.pair_j[p]])) pair_shear_.set(p, *h);
    }
  }
  if (effects_.obstacle) {
    nl_.build_fixed(grid_, g_, bumps_, skin);
    if (effects_.obstacle_friction) {
      fixed_shear_.resize(nl_.fixed_bump.size());
      const long n = (long)g_.size();
      if (!keep.empty()) {
#pragma omp parallel for schedule(static) if (parallel_)
        for (long k = 0; k < n; ++k)
          for (uint32_t e = nl_.fixed_start[k]; e < nl_.fixed_start[k + 1]; ++e)
            if (const Vec3* h = keep.find(g_.id[k], n + nl_.fixed_bump[e])) fixed_shear_.set(e, *h);
      }
    }
  }
  reference_ = g_.pos;
  refresh_centres();
  if (folded_walls_) find_near_walls();
  need_rebuild_ = false;
  ++rebuilds_;
}

void Simulation::compute_forces() {
  contacts_ = 0;
  max_overlap_ = 0;
  for (size_t k = 0; k < force_passes_.size(); ++k) {
    const double t0 = omp_get_wtime();
    (this->*force_passes_[k].run)(force_passes_[k].arg);
    pass_seconds_[k] += omp_get_wtime() - t0;
  }
}

std::vector<Simulation::Timing> Simulation::timings() const {
  std::vector<Timing> out;
  for (size_t k = 0; k < force_passes_.size(); ++k) out.push_back({pass_names_[k], pass_seconds_[k]});
  out.push_back({"integration", integrate_seconds_});
  out.push_back({"neighbour rebuild", rebuild_seconds_});
  return out;
}

namespace {
// Gives OpenMP its thread count back however step() ends (a stability report throws).
struct RestoreThreads {
  int threads;
  ~RestoreThreads() { omp_set_num_threads(threads); }
};
}  // namespace

void Simulation::step(long n) {
  const double drift = rebuild_drift();
  // The thread count of each step (thread_governor.hpp): the result does not depend on it. A fixed
  // count is the caller's (omp_set_num_threads) and is left alone.
  const bool govern = parallel_ && governor_.adaptive();
  std::optional<RestoreThreads> restore;
  if (govern) restore.emplace(RestoreThreads{governor_.all_threads()});
  for (long s = 0; s < n; ++s) {
    if (govern) omp_set_num_threads(governor_.threads());
    const double step_start = omp_get_wtime();
    // Within one call, a step's second half-kick is done in the next step's first loop; velocities
    // are whole-step values again when step() returns (and before a stability report).
    double t0 = step_start;
    if (!(this->*(s == 0 ? kick_drift_ : kick_carry_drift_))()) report_bad_grain();
    ++step_;
    double t1 = omp_get_wtime();
    integrate_seconds_ += t1 - t0;
    if (need_rebuild_ || max_displacement2_ > drift * drift) {
      rebuild();
      t0 = omp_get_wtime();
      rebuild_seconds_ += t0 - t1;
    }
    compute_forces();
    if (s + 1 == n || max_overlap_ > scene_.integration.max_overlap) {
      t0 = omp_get_wtime();
      (this->*kick_)();
      integrate_seconds_ += omp_get_wtime() - t0;
      check_stability();
    }
    if (govern) governor_.record(omp_get_wtime() - step_start);
  }
}

double Simulation::translational_energy() const {
  double e = 0;
  for (size_t id = 0; id < g_.size(); ++id) {
    const uint32_t k = index_of_id_[id];
    e += 0.5 * g_.mass[k] * g_.vel.get(k).squaredNorm();
  }
  return e;
}

double Simulation::max_speed() const {
  double v2 = 0;
  for (size_t k = 0; k < g_.size(); ++k) v2 = std::max(v2, g_.vel.get(k).squaredNorm());
  return std::sqrt(v2);
}

int64_t Simulation::most_energetic_grain() const {
  int64_t best = 0;
  double most = -1;
  for (size_t id = 0; id < g_.size(); ++id) {
    const uint32_t k = index_of_id_[id];
    const double e = 0.5 * g_.mass[k] * g_.vel.get(k).squaredNorm() + 0.5 * g_.omega.get(k).squaredNorm() / g_.inv_inertia[k];
    if (e > most) most = e, best = (int64_t)id;
  }
  return best;
}

double Simulation::kinetic_energy() const {
  // Summed in id order, so it does not depend on the memory layout.
  double e = 0;
  for (size_t id = 0; id < g_.size(); ++id) {
    const uint32_t k = index_of_id_[id];
    e += 0.5 * g_.mass[k] * g_.vel.get(k).squaredNorm();
    if (effects_.rotation) e += 0.5 * g_.omega.get(k).squaredNorm() / g_.inv_inertia[k];
  }
  return e;
}

Simulation::ContactSnapshot Simulation::contact_snapshot() const {
  if (pair_force_.size() != nl_.pair_i.size()) throw RunError("internal: contacts asked for before a force evaluation");
  if (!pair_forces_kept_)
    throw RunError("internal: contacts asked for of a force evaluation that kept only the cross pairs' forces "
                   "(Simulation::keep_pair_forces)");
  const size_t n = g_.size();
  ContactSnapshot out;
  out.count.assign(n, 0);
  // The same touching test as the law's (law::sphere_sphere: r^2 < reach^2, r^2 by law::dot), on the
  // same wrapped separation, so the counts are the step's tally exactly.
  auto touches = [](const Vec3& r, double reach) { return law::dot(law::v3(r), law::v3(r)) < reach * reach; };
  struct Touch {
    int64_t lo, hi;
    double fn;
  };
  std::vector<Touch> touch;
  for (size_t p = 0; p < nl_.pair_i.size(); ++p) {
    const uint32_t i = nl_.pair_i[p], j = nl_.pair_j[p];
    const Vec3 r(g_.pos.x(i) - g_.pos.x(j), grid_.wrap_dy(g_.pos.y(i) - g_.pos.y(j)), g_.pos.z(i) - g_.pos.z(j));
    const double reach = g_.radius[i] + g_.radius[j];
    if (!touches(r, reach)) continue;
    ++out.count[g_.id[i]], ++out.count[g_.id[j]];
    touch.push_back({std::min(g_.id[i], g_.id[j]), std::max(g_.id[i], g_.id[j]), pair_force_.get(p).dot(r) / r.norm()});
  }
  std::sort(touch.begin(), touch.end(), [](const Touch& a, const Touch& b) { return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi; });
  for (const Touch& t : touch) out.pairs.insert(out.pairs.end(), {t.lo, t.hi}), out.normal_force.push_back(t.fn);
  std::vector<Plane> planes;  // the surfaces where they are now (a vibrating base moved)
  for (const Surface& s : surfaces_) planes.push_back(s.at(time()));
  for (size_t k = 0; k < n; ++k) {
    const Vec3 x = g_.pos.get(k);
    const double R = g_.radius[k];
    int32_t& c = out.count[g_.id[k]];
    if (effects_.obstacle)
      for (uint32_t e = nl_.fixed_start[k]; e < nl_.fixed_start[k + 1]; ++e) {
        const uint32_t b = nl_.fixed_bump[e];
        const Vec3 r(x.x() - bumps_.pos.x(b), grid_.wrap_dy(x.y() - bumps_.pos.y(b)), x.z() - bumps_.pos.z(b));
        c += touches(r, R + bumps_.radius);
      }
    SurfaceContact sc;
    for (const Plane& p : planes) c += p.contact(x, R, outlet_open_, sc);
  }
  return out;
}

namespace {
std::string where(const Grains& g, size_t k) {
  std::ostringstream s;
  s << "grain " << g.id[k] << " (d = " << 2 * g.radius[k] << ") at (" << g.pos.x(k) << ", " << g.pos.y(k) << ", "
    << g.pos.z(k) << ") moving (" << g.vel.x(k) << ", " << g.vel.y(k) << ", " << g.vel.z(k) << ")";
  return s.str();
}
}  // namespace

void Simulation::report_bad_grain() const {
  for (size_t k = 0; k < g_.size(); ++k) {
    const double sum = g_.pos.x(k) + g_.pos.y(k) + g_.pos.z(k) + g_.vel.x(k) + g_.vel.y(k) + g_.vel.z(k);
    if (!std::isfinite(sum))
      throw RunError("non-finite position or velocity at step " + std::to_string(step_ + 1) + ": " + where(g_, k));
  }
  throw RunError("non-finite value at step " + std::to_string(step_ + 1));
}

void Simulation::check_stability() const {
  const double bound = scene_.integration.max_overlap;
  if (max_overlap_ <= bound) return;
  // Find the worst contact to name it (rare path: only on failure).
  std::ostringstream m;
  m << "overlap " << max_overlap_ << " exceeds integration.max_overlap = " << bound << " at step " << step_ << ": ";
  double worst = 0;
  std::string what;
  for (size_t p = 0; p < nl_.pair_i.size(); ++p) {
    const uint32_t i = nl_.pair_i[p], j = nl_.pair_j[p];
    Vec3 r = g_.pos.get(i) - g_.pos.get(j);
    r.y() = grid_.wrap_dy(r.y());
    const double ov = g_.radius[i] + g_.radius[j] - r.norm();
    if (ov > worst) worst = ov, what = "contact between " + where(g_, i) + " and " + where(g_, j);
  }
  for (size_t k = 0; k < g_.size() && effects_.obstacle; ++k)
    for (uint32_t e = nl_.fixed_start[k]; e < nl_.fixed_start[k + 1]; ++e) {
      const uint32_t b = nl_.fixed_bump[e];
      Vec3 r = g_.pos.get(k) - bumps_.pos.get(b);
      const double ov = g_.radius[k] + bumps_.radius - r.norm();
      if (ov > worst) worst = ov, what = "contact between " + where(g_, k) + " and obstacle bump " + std::to_string(b);
    }
  if (what.empty() || worst < max_overlap_ * (1 - 1e-9)) what = "a surface contact";
  for (size_t k = 0; k < g_.size() && what == "a surface contact"; ++k)
    for (const Surface& s : surfaces_) {
      SurfaceContact c;
      if (s.at(time()).contact(g_.pos.get(k), g_.radius[k], outlet_open_, c) && c.overlap >= max_overlap_ * (1 - 1e-9)) {
        what = "contact with the " + s.name + " surface of " + where(g_, k);
        break;
      }
    }
  throw RunError(m.str() + what);
}

}  // namespace silo
