// The force passes of one step. Each grain's force is summed in a fixed order (pairs by partner id,
// gravity, obstacle bumps by index, then the walls in a fixed order), and every pass is a loop whose
// iterations are independent, so the result is bitwise the same for any thread count.
#include <algorithm>
#include <cmath>

#include "contact_law.hpp"
#include "simulation.hpp"

namespace silo {

namespace {

// The pair pass in blocks: each block's gathered inputs are copied into contiguous lanes (structure
// of arrays), the contact law runs over the lanes with no gathers, so that it vectorises, and writes
// the pairs' forces and histories in place. Every lane does the scalar law's IEEE operations: the
// same bits, whatever the vector width or the thread count.
constexpr int lanes = 64;  // a block's lanes stay in the L1 cache
enum Lane { RX, RY, RZ, REACH, ME, DVX, DVY, DVZ, LX, LY, LZ, OVERLAP, lane_fields };
struct alignas(64) PairLanes {
  double a[lane_fields][lanes];
};

// Pairs q0 .. q0 + n - 1; shear, force and nxft point at pair q0's packed xyz.
template <bool Friction>
[[gnu::always_inline]] inline long law_on_lanes(const SpringDashpot& law_in, double dt, int n, PairLanes& L,
                                                double* __restrict shear, double* __restrict force,
                                                double* __restrict nxft) {
  using law::V3;
  auto& a = L.a;
  const SpringDashpot law = law_in;  // a local: nothing the loop stores can alias it
  long touching = 0;
#pragma GCC ivdep
  for (int l = 0; l < n; ++l) {
    const V3 s0 = Friction ? V3{shear[3 * l], shear[3 * l + 1], shear[3 * l + 2]} : V3{0, 0, 0};
    const V3 lever = Friction ? V3{a[LX][l], a[LY][l], a[LZ][l]} : V3{0, 0, 0};
    const law::Contact c = law::grain_grain<Friction>(law, V3{a[RX][l], a[RY][l], a[RZ][l]}, a[REACH][l],
                                                      V3{a[DVX][l], a[DVY][l], a[DVZ][l]}, lever, a[ME][l], s0, dt);
    touching += c.touching;
    force[3 * l] = c.f.force.x, force[3 * l + 1] = c.f.force.y, force[3 * l + 2] = c.f.force.z;
    if (Friction) {
      nxft[3 * l] = c.f.n_cross_ft.x, nxft[3 * l + 1] = c.f.n_cross_ft.y, nxft[3 * l + 2] = c.f.n_cross_ft.z;
      shear[3 * l] = c.shear.x, shear[3 * l + 1] = c.shear.y, shear[3 * l + 2] = c.shear.z;  // 0 if open
    }
    a[OVERLAP][l] = c.overlap;
  }
  return touching;
}

// One copy per instruction set, picked when the program loads; all give the same bits.
#define SILO_LAW_ON_LANES(name, friction)                                                                  \
  [[gnu::target_clones("avx512f", "avx2", "default")]] long name(const SpringDashpot& law, double dt, int n, \
                                                                 PairLanes& L, double* shear, double* force, \
                                                                 double* nxft) {                            \
    return law_on_lanes<friction>(law, dt, n, L, shear, force, nxft);                                      \
  }
SILO_LAW_ON_LANES(law_on_lanes_frictional, true)
SILO_LAW_ON_LANES(law_on_lanes_frictionless, false)
#undef SILO_LAW_ON_LANES

}  // namespace

template <bool Friction>
void Simulation::pair_pass() {
  const long np = (long)nl_.pair_i.size();
  const auto& c = scene_.contact;
  const SpringDashpot law{c.k_n, c.gamma_n, c.k_t, c.gamma_t, c.mu};
  const double dt = scene_.integration.dt;
  const long nb = (np + lanes - 1) / lanes;
  long contacts = 0;
  double worst = 0;
#pragma omp parallel if (parallel_) reduction(+ : contacts) reduction(max : worst)
  {
    PairLanes L;
    auto& a = L.a;
#pragma omp for schedule(static)
    for (long b = 0; b < nb; ++b) {
      const long q0 = b * lanes;
      const int n = (int)std::min<long>(lanes, np - q0);
      for (int l = 0; l < n; ++l) {
        const uint32_t i = nl_.pair_i[q0 + l], j = nl_.pair_j[q0 + l];
        const double R_i = g_.radius[i], R_j = g_.radius[j];
        a[RX][l] = g_.pos.x(i) - g_.pos.x(j);
        a[RY][l] = grid_.wrap_dy(g_.pos.y(i) - g_.pos.y(j));
        a[RZ][l] = g_.pos.z(i) - g_.pos.z(j);
        a[REACH][l] = R_i + R_j;
        a[ME][l] = 1.0 / (g_.inv_mass[i] + g_.inv_mass[j]);
        a[DVX][l] = g_.vel.x(i) - g_.vel.x(j);
        a[DVY][l] = g_.vel.y(i) - g_.vel.y(j);
        a[DVZ][l] = g_.vel.z(i) - g_.vel.z(j);
        if (Friction) {
          a[LX][l] = R_i * g_.omega.x(i) + R_j * g_.omega.x(j);
          a[LY][l] = R_i * g_.omega.y(i) + R_j * g_.omega.y(j);
          a[LZ][l] = R_i * g_.omega.z(i) + R_j * g_.omega.z(j);
        }
      }
      double* shear = Friction ? &pair_shear_.x(q0) : nullptr;
      double* nxft = Friction ? &pair_nxft_.x(q0) : nullptr;
      contacts += (Friction ? law_on_lanes_frictional : law_on_lanes_frictionless)(law, dt, n, L, shear,
                                                                                    &pair_force_.x(q0), nxft);
      for (int l = 0; l < n; ++l) worst = std::max(worst, a[OVERLAP][l]);
    }
  }
  contacts_ += contacts;
  max_overlap_ = std::max(max_overlap_, worst);
}

template <bool PairTorque, bool Rotation>
void Simulation::gather_pass() {
  const long n = (long)g_.size();
  const double gravity = scene_.gravity;
#pragma omp parallel for schedule(static) if (parallel_)
  for (long k = 0; k < n; ++k) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    // The pair's force acts on its lower-id grain; the other gets the reaction. Partners in id order.
    const uint32_t e0 = nl_.start[k], e1 = nl_.higher[k], e2 = nl_.start[k + 1];
    // One loop over the entries: f - F == f + (-1 F) exactly, so the sign is a factor, not a branch.
    const double R = g_.radius[k];
    for (uint32_t e = e0; e < e2; ++e) {
      const uint32_t p = nl_.entry_pair[e];
      const double sign = e < e1 ? -1.0 : 1.0;
      f += sign * pair_force_.get(p);
      if (PairTorque) t -= R * pair_nxft_.get(p);
    }
    f.y() -= g_.mass[k] * gravity;
    g_.force.set(k, f);
    if (Rotation) g_.torque.set(k, t);
  }
}

template <bool Friction>
void Simulation::obstacle_pass() {
  const long n = (long)g_.size();
  const auto& c = scene_.contact;
  const SpringDashpot law{c.k_n, c.gamma_n, c.k_t, c.gamma_t, scene_.obstacle->mu};
  const double dt = scene_.integration.dt, Rb = bumps_.radius;
  long contacts = 0;
  double worst = 0;
#pragma omp parallel for schedule(static) if (parallel_) reduction(+ : contacts) reduction(max : worst)
  for (long k = 0; k < n; ++k) {
    const uint32_t e0 = nl_.fixed_start[k], e1 = nl_.fixed_start[k + 1];
    if (e0 == e1) continue;
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    const Vec3 x = g_.pos.get(k), v = g_.vel.get(k), w = Friction ? g_.omega.get(k) : Vec3::Zero();
    const double R = g_.radius[k], m = g_.mass[k];  // against a fixed grain, m_e is the grain's own mass
    for (uint32_t e = e0; e < e1; ++e) {
      const uint32_t b = nl_.fixed_bump[e];
      const Vec3 r(x.x() - bumps_.pos.x(b), grid_.wrap_dy(x.y() - bumps_.pos.y(b)), x.z() - bumps_.pos.z(b));
      Vec3 shear = Friction ? fixed_shear_.get(e) : Vec3::Zero();
      ContactForce cf;
      double overlap;
      if (grain_grain<Friction>(law, r, R, Rb, v, w, Vec3::Zero(), Vec3::Zero(), m, shear, dt, cf, overlap)) {
        f += cf.force;
        if (Friction) t -= R * cf.n_cross_ft;
        ++contacts;
        worst = std::max(worst, overlap);
      }
      if (Friction) fixed_shear_.set(e, shear);  // zero if the contact is open
    }
    g_.force.set(k, g_.force.get(k) + f);
    if (Friction) g_.torque.set(k, g_.torque.get(k) + t);
  }
  contacts_ += contacts;
  max_overlap_ = std::max(max_overlap_, worst);
}

template <Wall W, bool Friction>
void Simulation::wall_pass() {
  const long n = (long)g_.size();
  const auto& c = scene_.contact;
  const auto& mu = scene_.walls;
  const double wall_mu = W == front ? mu.front : W == rear ? mu.rear : W == base ? mu.base : mu.side;
  const SpringDashpot law{c.k_n, c.gamma_n, c.k_t, c.gamma_t, wall_mu};
  const double dt = scene_.integration.dt, t = scene_.silo.thickness, hw = 0.5 * scene_.silo.width;
  const double half_aperture = 0.5 * scene_.silo.aperture;
  const bool open = outlet_open_;
  VecArray& history = wall_shear_[W];
  long contacts = 0;
  double worst = 0;
#pragma omp parallel for schedule(static) if (parallel_) reduction(+ : contacts) reduction(max : worst)
  for (long k = 0; k < n; ++k) {
    const Vec3 x = g_.pos.get(k);
    const double R = g_.radius[k];
    // Cheap test first: most grains touch no side wall and not the base.
    bool near;
    if constexpr (W == front) near = x.z() < R;
    else if constexpr (W == rear) near = x.z() > t - R;
    else if constexpr (W == side_left) near = x.x() < -hw + R;
    else if constexpr (W == side_right) near = x.x() > hw - R;
    else near = std::abs(x.y()) < R;
    if (!near) {
      if (Friction) history.zero(k);
      continue;
    }
    Vec3 shear = Friction ? history.get(k) : Vec3::Zero();
    const Vec3 v = g_.vel.get(k), w = Friction ? g_.omega.get(k) : Vec3::Zero();
    const double m = g_.mass[k];
    ContactForce f;
    double overlap;
    bool touching;
    if constexpr (W == front) touching = grain_plane<Friction>(law, x, R, v, w, m, Vec3::Zero(), Vec3::UnitZ(), shear, dt, f, overlap);
    else if constexpr (W == rear) touching = grain_plane<Friction>(law, x, R, v, w, m, Vec3(0, 0, t), -Vec3::UnitZ(), shear, dt, f, overlap);
    else if constexpr (W == side_left) touching = grain_plane<Friction>(law, x, R, v, w, m, Vec3(-hw, 0, 0), Vec3::UnitX(), shear, dt, f, overlap);
    else if constexpr (W == side_right) touching = grain_plane<Friction>(law, x, R, v, w, m, Vec3(hw, 0, 0), -Vec3::UnitX(), shear, dt, f, overlap);
    else {
      // The base: the plane y = 0 outside the aperture, and the aperture's two edges (lines along z),
      // whichever holds the point of the base nearest to the grain; a closed outlet is all plane.
      if (!open || std::abs(x.x()) >= half_aperture) {
        const Vec3 normal(0, x.y() >= 0 ? 1.0 : -1.0, 0);
        touching = grain_plane<Friction>(law, x, R, v, w, m, Vec3::Zero(), normal, shear, dt, f, overlap);
      } else {
        const Vec3 edge(x.x() > 0 ? half_aperture : -half_aperture, 0, 0);
        touching = grain_edge<Friction>(law, x, R, v, w, m, edge, Vec3::UnitZ(), shear, dt, f, overlap);
      }
    }
    if (touching) {
      g_.force.set(k, g_.force.get(k) + f.force);
      if (Friction) g_.torque.set(k, g_.torque.get(k) - R * f.n_cross_ft);
      ++contacts;
      worst = std::max(worst, overlap);
    } else {
      shear.setZero();
    }
    if (Friction) history.set(k, shear);
  }
  contacts_ += contacts;
  max_overlap_ = std::max(max_overlap_, worst);
}

// The first half-kick and the drift of a step. With Carry, the last step's second half-kick is done
// first, in the same loop (v + h a + h a: the same operations as two separate loops, one pass).
template <bool Rotation, bool Carry>
bool Simulation::kick_drift() {
  const long n = (long)g_.size();
  const double dt = scene_.integration.dt, h = 0.5 * dt;
  const double exit_y = scene_.recirculation.exit_y, Ly = grid_.Ly, top = exit_y + Ly;
  double disp2 = 0;
  int64_t dm = 0, dc = 0;
  int bad = 0;
#pragma omp parallel for schedule(static) if (parallel_) reduction(max : disp2) reduction(+ : dm, dc) reduction(| : bad)
  for (long k = 0; k < n; ++k) {
    const double im = g_.inv_mass[k];
    const double ax = h * g_.force.x(k) * im, ay = h * g_.force.y(k) * im, az = h * g_.force.z(k) * im;
    double vx = g_.vel.x(k), vy = g_.vel.y(k), vz = g_.vel.z(k);
    if (Carry) vx += ax, vy += ay, vz += az;
    vx += ax, vy += ay, vz += az;
    g_.vel.x(k) = vx, g_.vel.y(k) = vy, g_.vel.z(k) = vz;
    if (Rotation) {
      const double ii = g_.inv_inertia[k];
      const double bx = h * g_.torque.x(k) * ii, by = h * g_.torque.y(k) * ii, bz = h * g_.torque.z(k) * ii;
      double wx = g_.omega.x(k), wy = g_.omega.y(k), wz = g_.omega.z(k);
      if (Carry) wx += bx, wy += by, wz += bz;
      g_.omega.x(k) = wx + bx, g_.omega.y(k) = wy + by, g_.omega.z(k) = wz + bz;
    }
    const double y_old = g_.pos.y(k);
    const double x = g_.pos.x(k) + dt * vx, z = g_.pos.z(k) + dt * vz;
    double y = y_old + dt * vy;
    // Net mass through the outlet plane, downward positive, in exact fixed point.
    if ((y_old >= 0) != (y >= 0)) {
      const int64_t q = std::llround(g_.mass[k] / mass_quantum);
      if (y < 0) dm += q, ++dc;
      else dm -= q, --dc;
    }
    // Recirculation: below exit_y, re-enter at the top with the same velocity.
    if (y < exit_y) y += Ly;
    else if (y >= top) y -= Ly;
    g_.pos.x(k) = x, g_.pos.y(k) = y, g_.pos.z(k) = z;
    const double dx = x - reference_.x(k), dy = grid_.wrap_dy(y - reference_.y(k)), dz = z - reference_.z(k);
    disp2 = std::max(disp2, dx * dx + dy * dy + dz * dz);
    bad |= !std::isfinite(x + y + z + vx + vy + vz);
  }
  outflow_fixed_ += dm;
  outflow_count_ += dc;
  max_displacement2_ = disp2;
  return !bad;
}

template <bool Rotation>
void Simulation::kick() {
  const long n = (long)g_.size();
  const double h = 0.5 * scene_.integration.dt;
#pragma omp parallel for schedule(static) if (parallel_)
  for (long k = 0; k < n; ++k) {
    const double im = g_.inv_mass[k];
    g_.vel.x(k) += h * g_.force.x(k) * im;
    g_.vel.y(k) += h * g_.force.y(k) * im;
    g_.vel.z(k) += h * g_.force.z(k) * im;
    if (Rotation) {
      const double ii = g_.inv_inertia[k];
      g_.omega.x(k) += h * g_.torque.x(k) * ii;
      g_.omega.y(k) += h * g_.torque.y(k) * ii;
      g_.omega.z(k) += h * g_.torque.z(k) * ii;
    }
  }
}

template <Wall W>
Simulation::Pass Simulation::wall_pass_for(bool friction) {
  return friction ? &Simulation::wall_pass<W, true> : &Simulation::wall_pass<W, false>;
}

void Simulation::assemble() {
  const Effects& e = effects_;
  force_passes_.clear();
  pass_names_ = {e.grain_friction ? "grain-grain (frictional)" : "grain-grain (frictionless)", "gather"};
  if (e.obstacle) pass_names_.push_back(e.obstacle_friction ? "obstacle (frictional)" : "obstacle (frictionless)");
  for (int w = 0; w < wall_count; ++w)
    pass_names_.push_back(std::string("wall ") + wall_names[w] + (e.wall_friction[w] ? " (frictional)" : " (frictionless)"));
  force_passes_.push_back(e.grain_friction ? &Simulation::pair_pass<true> : &Simulation::pair_pass<false>);
  force_passes_.push_back(e.grain_friction ? &Simulation::gather_pass<true, true>
                          : e.rotation     ? &Simulation::gather_pass<false, true>
                                           : &Simulation::gather_pass<false, false>);
  if (e.obstacle)
    force_passes_.push_back(e.obstacle_friction ? &Simulation::obstacle_pass<true> : &Simulation::obstacle_pass<false>);
  force_passes_.push_back(wall_pass_for<front>(e.wall_friction[front]));
  force_passes_.push_back(wall_pass_for<rear>(e.wall_friction[rear]));
  force_passes_.push_back(wall_pass_for<side_left>(e.wall_friction[side_left]));
  force_passes_.push_back(wall_pass_for<side_right>(e.wall_friction[side_right]));
  force_passes_.push_back(wall_pass_for<base>(e.wall_friction[base]));
  pass_seconds_.assign(force_passes_.size(), 0.0);
  if (e.rotation) {
    kick_drift_ = &Simulation::kick_drift<true, false>;
    kick_carry_drift_ = &Simulation::kick_drift<true, true>;
    kick_ = &Simulation::kick<true>;
  } else {
    kick_drift_ = &Simulation::kick_drift<false, false>;
    kick_carry_drift_ = &Simulation::kick_drift<false, true>;
    kick_ = &Simulation::kick<false>;
  }
}

}  // namespace silo
