// The contact law of the paper: linear spring-dashpot with tangential history (Silbert et al. 2001),
// as a type that owns its parameters (their scene keys), its collision time and restitution, its
// stored energy and its force. No I/O, no globals. A surface (surface.hpp) says where a contact is;
// the law says what force it gives; forces.cpp joins them. A second law is one more type with the
// same members plus one line in laws.hpp.
//
// Conventions: n is the unit normal pointing from the other body towards grain i; the force returned
// acts on grain i. The tangential displacement `shear` is the contact's history: it is carried into
// the current tangent plane every step, grows with the tangential slip, and is rescaled when the
// contact slides (Coulomb cap). The caller drops it when the contact opens.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace silo {

using Vec3 = Eigen::Vector3d;

// The law on a plain 3-vector of doubles, branch-free: the pair pass runs it on vector lanes
// (Eigen's small vectors use SSE intrinsics, which a loop cannot be vectorised across). Every
// operation is the one the Eigen expression would do, reductions in Eigen's order
// ((x0 y0 + x1 y1) + x2 y2): the same bits on a lane, in a scalar call or in Eigen.
namespace law {

struct V3 {
  double x, y, z;
};
[[gnu::always_inline]] inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
[[gnu::always_inline]] inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
[[gnu::always_inline]] inline V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
[[gnu::always_inline]] inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
[[gnu::always_inline]] inline V3 operator*(V3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
[[gnu::always_inline]] inline V3 operator/(V3 a, double s) { return {a.x / s, a.y / s, a.z / s}; }
[[gnu::always_inline]] inline double dot(V3 a, V3 b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
[[gnu::always_inline]] inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// a if c, else b: a blend, not a branch.
[[gnu::always_inline]] inline V3 select(bool c, V3 a, V3 b) { return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z}; }
inline V3 v3(const Vec3& a) { return {a.x(), a.y(), a.z()}; }
inline Vec3 eigen(V3 a) { return {a.x, a.y, a.z}; }

struct Force {
  V3 force, n_cross_ft;
};

}  // namespace law

// A law's parameter as the scene names it (docs/scene.md): key, member, and whether it must be > 0.
template <class Law>
struct LawParameter {
  const char* key;
  double Law::*value;
  bool positive;
};

struct SpringDashpot {
  static constexpr const char* name = "linear_spring_dashpot";
  double k_n, gamma_n, k_t, gamma_t, mu;
  static constexpr LawParameter<SpringDashpot> parameters[] = {{"k_n", &SpringDashpot::k_n, true},
                                                                {"gamma_n", &SpringDashpot::gamma_n, false},
                                                                {"k_t", &SpringDashpot::k_t, false},
                                                                {"gamma_t", &SpringDashpot::gamma_t, false},
                                                                {"mu", &SpringDashpot::mu, false}};

  // mu = 0 is the normal-only path: no history, no torque.
  bool frictional() const { return mu > 0; }
  // Duration of a collision with effective mass m_e: half a period of the damped oscillator of
  // Eq. (1), pi / sqrt(k_n/m_e - gamma_n^2/4); infinite when overdamped (no bounce).
  double collision_time(double m_e) const {
    const double w2 = k_n / m_e - 0.25 * gamma_n * gamma_n;
    return w2 > 0 ? M_PI / std::sqrt(w2) : INFINITY;
  }
  // Normal restitution of that collision, exp(-gamma_n t_c / 2).
  double restitution(double m_e) const { return std::exp(-0.5 * gamma_n * collision_time(m_e)); }
  // Elastic energy a contact stores: 1/2 k_n delta^2 + 1/2 k_t |delta_t|^2.
  double stored_energy(double overlap, const Vec3& shear) const {
    return 0.5 * k_n * overlap * overlap + 0.5 * k_t * shear.squaredNorm();
  }

  // Eqs. (1) and (2) for a contact of overlap delta, normal n, relative velocity v_rel of grain i's
  // contact point with respect to the other body's, effective mass m_e.
  template <bool Friction>
  [[gnu::always_inline]] law::Force force(double delta, law::V3 n, law::V3 v_rel, double m_e, law::V3& shear,
                                          double dt) const {
    using namespace law;
    const double v_n = dot(v_rel, n);
    // Eq. (1): F_n = k_n delta_n n - m_e gamma_n v_n
    const double f_n = k_n * delta - m_e * gamma_n * v_n;
    Force out{f_n * n, {0, 0, 0}};
    if constexpr (Friction) {
      const V3 v_t = v_rel - v_n * n;
      // Carry the history into the current tangent plane, keeping its length (the contact rolled).
      const double len0_2 = dot(shear, shear);
      shear = shear - dot(shear, n) * n;
      const double len1_2 = dot(shear, shear);
      // Divisions and roots are done on every path and selected after (x * 1.0 == x exactly): a
      // loop cannot be vectorised over an operation that might trap on some paths only.
      const double keep_length = std::sqrt(len0_2 / len1_2);
      shear = shear * (len1_2 > 0 ? keep_length : 1.0);
      shear = shear + v_t * dt;
      // Eq. (2): F_t = -k_t delta_t - m_e gamma_t v_t, capped at mu |F_n| (Coulomb).
      V3 f_t = -k_t * shear - m_e * gamma_t * v_t;
      const double cap = mu * std::abs(f_n);
      const double ft2 = dot(f_t, f_t);
      const bool sliding = ft2 > cap * cap;
      const double to_cap = cap / std::sqrt(ft2);
      f_t = f_t * (sliding ? to_cap : 1.0);
      // Sliding: the spring stretch consistent with the capped force.
      const V3 stretch = select(k_t > 0, -(f_t + m_e * gamma_t * v_t) / k_t, {0, 0, 0});
      shear = select(sliding, stretch, shear);
      out.force = out.force + f_t;
      out.n_cross_ft = cross(n, f_t);
    }
    return out;
  }
};

namespace law {

// Grain-grain, from what the pair pass gathers: r_ij = x_i - x_j (after the periodic minimum image),
// reach = R_i + R_j, dv = v_i - v_j, and the radius-weighted spins lever = R_i w_i + R_j w_j. A
// contact that is not touching has no force, no overlap and no history (shear zero). Arguments and
// result by value: a vectorised loop must not take the address of its locals.
struct Contact {
  Force f;
  V3 shear;
  double overlap;
  bool touching;
};

template <bool Friction, class Law>
[[gnu::always_inline]] inline Contact grain_grain(const Law& p, V3 r_ij, double reach, V3 dv, V3 lever, double m_e,
                                                  V3 shear, double dt) {
  const double r2 = dot(r_ij, r_ij);
  const bool touching = r2 < reach * reach;
  const double inv_r = 1.0 / std::sqrt(r2);
  const V3 n = r_ij * inv_r;
  const double delta = reach - r2 * inv_r;  // delta_n = 0.5 (d_i + d_j) - r_ij
  // Velocity of i's contact point relative to j's; without friction only the normal part matters
  // (and rotation is not integrated).
  const V3 v_rel = Friction ? dv - cross(lever, n) : dv;
  const Force f = p.template force<Friction>(delta, n, v_rel, m_e, shear, dt);
  const V3 zero{0, 0, 0};
  return {{select(touching, f.force, zero), select(touching, f.n_cross_ft, zero)},
          Friction ? select(touching, shear, zero) : shear, touching ? delta : 0.0, touching};
}

}  // namespace law

// The same law on Eigen vectors, for the per-grain passes (obstacle, surfaces) and the tests.
struct ContactForce {
  Vec3 force;       // on grain i
  Vec3 n_cross_ft;  // n x F_t: the torque on a body touching at distance R along -n is -R (n x F_t)
};

template <bool Friction, class Law>
[[gnu::always_inline]] inline ContactForce contact_force(const Law& p, double delta, const Vec3& n, const Vec3& v_rel,
                                                         double m_e, Vec3& shear, double dt) {
  law::V3 s = law::v3(shear);
  const law::Force f = p.template force<Friction>(delta, law::v3(n), law::v3(v_rel), m_e, s, dt);
  shear = law::eigen(s);
  return {law::eigen(f.force), law::eigen(f.n_cross_ft)};
}

// Grain-grain, as law::grain_grain.
template <bool Friction, class Law>
[[gnu::always_inline]] inline bool grain_grain(const Law& p, const Vec3& r_ij, double R_i, double R_j, const Vec3& v_i,
                                               const Vec3& w_i, const Vec3& v_j, const Vec3& w_j, double m_e, Vec3& shear,
                                               double dt, ContactForce& out, double& overlap) {
  using law::v3;
  const law::V3 lever = Friction ? R_i * v3(w_i) + R_j * v3(w_j) : law::V3{0, 0, 0};
  const law::Contact c = law::grain_grain<Friction>(p, v3(r_ij), R_i + R_j, v3(v_i) - v3(v_j), lever, m_e, v3(shear), dt);
  shear = law::eigen(c.shear);
  out = {law::eigen(c.f.force), law::eigen(c.f.n_cross_ft)};
  overlap = c.overlap;
  return c.touching;
}

}  // namespace silo
