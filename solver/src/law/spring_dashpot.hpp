// The contact law of the paper: linear spring-dashpot with tangential history (Silbert et al. 2001),
// Eqs. (1) and (2); LAMMPS's gran/hooke/history.
#pragma once

#include "law/contact_law.hpp"

namespace silo {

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
  // The force does not depend on the radii: the pair pass need not gather R_e.
  static constexpr bool uses_radius = false;

  // Duration of a collision: half a period of the damped oscillator of Eq. (1),
  // pi / sqrt(k_n/m_e - gamma_n^2/4), whatever the radii and the speed; infinite when overdamped.
  double collision_time(const Impact& i) const {
    const double w2 = k_n / i.m_e - 0.25 * gamma_n * gamma_n;
    return w2 > 0 ? M_PI / std::sqrt(w2) : INFINITY;
  }
  // Normal restitution of that collision, exp(-gamma_n t_c / 2).
  double restitution(const Impact& i) const { return std::exp(-0.5 * gamma_n * collision_time(i)); }
  // Elastic energy a contact stores: 1/2 k_n delta^2 + 1/2 k_t |delta_t|^2.
  double stored_energy(double overlap, double /*R_e*/, const Vec3& shear) const {
    return 0.5 * k_n * overlap * overlap + 0.5 * k_t * shear.squaredNorm();
  }

  // Eqs. (1) and (2) for the contact c (contact_law.hpp): overlap delta, normal n, relative velocity
  // v_rel of grain i's contact point with respect to the other body's, effective mass m_e.
  template <bool Friction>
  [[gnu::always_inline]] law::Force force(law::ContactPoint c, law::V3& shear, double dt) const {
    using namespace law;
    const double delta = c.overlap, m_e = c.m_e;
    const V3 n = c.n, v_rel = c.v_rel;
    const double v_n = dot(v_rel, n);
    // Eq. (1): F_n = k_n delta_n n - m_e gamma_n v_n
    const double f_n = k_n * delta - m_e * gamma_n * v_n;
    Force out{f_n * n, {0, 0, 0}};
    if constexpr (Friction) {
      const V3 v_t = v_rel - v_n * n;
      shear = carried_history(shear, n, v_t, dt);
      // Eq. (2): F_t = -k_t delta_t - m_e gamma_t v_t, capped at mu |F_n| (Coulomb).
      const Capped capped = coulomb_cap(-k_t * shear - m_e * gamma_t * v_t, f_n, mu);
      const V3 f_t = capped.f_t;
      // Sliding: the spring stretch consistent with the capped force.
      const V3 stretch = select(k_t > 0, -(f_t + m_e * gamma_t * v_t) / k_t, {0, 0, 0});
      shear = select(capped.sliding, stretch, shear);
      out.force = out.force + f_t;
      out.n_cross_ft = cross(n, f_t);
    }
    return out;
  }
};

}  // namespace silo
