// A Hertzian law with tangential history: LAMMPS's gran/hertz/history (pair_style and fix wall/gran),
// the spring-dashpot's terms (spring_dashpot.hpp, Eqs. 1-2) each scaled by sqrt(delta_n R_e):
//   F_n = sqrt(delta_n R_e) (k_n delta_n n - m_e gamma_n v_n),
//   F_t = -sqrt(delta_n R_e) (k_t delta_t + m_e gamma_t v_t), capped at mu |F_n|.
// k_n is then (4/3) E* in Hertz's F = (4/3) E* sqrt(R_e) delta^(3/2). Its collision has no closed
// form with damping: the collision time and restitution are those of the normal equation of motion
// integrated numerically at the impact speed the scene gives (impact_speed).
#pragma once

#include <cmath>

#include "law/contact_law.hpp"

namespace silo {

// The normal collision of a law whose force is F(delta, delta') along n, from first touch at speed v:
// its duration and restitution, by RK4 on m_e delta'' = -F (steps of 1e-5 of the undamped Hertz time
// `scale`), the end where delta returns to 0, interpolated. Overdamped (no return within 50 scales):
// infinite time, restitution 0.
struct NormalCollision {
  double time, restitution;
};
template <class F>
NormalCollision integrate_normal_collision(F&& force, double m_e, double v, double scale) {
  const double h = 1e-5 * scale;
  double x = 0, u = v, t = 0;
  auto acc = [&](double xx, double uu) { return -force(xx, uu) / m_e; };
  while (t < 50 * scale) {
    const double k1x = u, k1u = acc(x, u);
    const double k2x = u + 0.5 * h * k1u, k2u = acc(x + 0.5 * h * k1x, u + 0.5 * h * k1u);
    const double k3x = u + 0.5 * h * k2u, k3u = acc(x + 0.5 * h * k2x, u + 0.5 * h * k2u);
    const double k4x = u + h * k3u, k4u = acc(x + h * k3x, u + h * k3u);
    const double x1 = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x), u1 = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (x1 <= 0 && t > 0) {
      const double f = x / (x - x1);  // where delta crosses 0 within the step
      return {t + f * h, -(u + f * (u1 - u)) / v};
    }
    x = x1, u = u1, t += h;
  }
  return {INFINITY, 0};
}

struct HertzHistory {
  static constexpr const char* name = "hertz_history";
  double k_n, gamma_n, k_t, gamma_t, mu, impact_speed;
  static constexpr LawParameter<HertzHistory> parameters[] = {{"k_n", &HertzHistory::k_n, true},
                                                               {"gamma_n", &HertzHistory::gamma_n, false},
                                                               {"k_t", &HertzHistory::k_t, false},
                                                               {"gamma_t", &HertzHistory::gamma_t, false},
                                                               {"mu", &HertzHistory::mu, false},
                                                               {"impact_speed", &HertzHistory::impact_speed, true}};

  bool frictional() const { return mu > 0; }
  static constexpr bool uses_radius = true;

  // The undamped Hertz collision at impact_speed v: t_c = 2 (2/5) B(2/5, 1/2) delta_max / v with
  // delta_max = (15 m_e v^2 / (16 E* sqrt(R_e)))^(2/5), E* = 3 k_n / 4 (about 2.87 (m_e^2 / (R_e E*^2 v))^(1/5)).
  double undamped_collision_time(const Impact& i) const {
    const double E = 0.75 * k_n, v = impact_speed;
    const double delta_max = std::pow(15 * i.m_e * v * v / (16 * E * std::sqrt(i.R_e)), 0.4);
    const double beta = std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    return 2 * 0.4 * beta * delta_max / v;
  }
  NormalCollision collision(const Impact& i) const {
    auto f = [&](double x, double u) { return std::sqrt(std::max(x, 0.0) * i.R_e) * (k_n * x + i.m_e * gamma_n * u); };
    return integrate_normal_collision(f, i.m_e, impact_speed, undamped_collision_time(i));
  }
  double collision_time(const Impact& i) const { return collision(i).time; }
  double restitution(const Impact& i) const { return collision(i).restitution; }
  // Elastic energy: the normal spring's integral, (2/5) k_n sqrt(R_e) delta^(5/2), plus the
  // tangential 1/2 k_t sqrt(delta R_e) |delta_t|^2 (the spring as scaled at this overlap).
  double stored_energy(double overlap, double R_e, const Vec3& shear) const {
    const double p = std::sqrt(overlap * R_e);
    return 0.4 * k_n * p * overlap * overlap + 0.5 * k_t * p * shear.squaredNorm();
  }

  template <bool Friction>
  [[gnu::always_inline]] law::Force force(law::ContactPoint c, law::V3& shear, double dt) const {
    using namespace law;
    const double delta = c.overlap, m_e = c.m_e;
    const V3 n = c.n, v_rel = c.v_rel;
    const double p = std::sqrt(std::max(delta, 0.0) * c.R_e);  // the Hertz factor sqrt(delta_n R_e)
    const double v_n = dot(v_rel, n);
    const double f_n = p * (k_n * delta - m_e * gamma_n * v_n);
    Force out{f_n * n, {0, 0, 0}};
    if constexpr (Friction) {
      const V3 v_t = v_rel - v_n * n;
      shear = carried_history(shear, n, v_t, dt);
      const Capped capped = coulomb_cap(-p * (k_t * shear + m_e * gamma_t * v_t), f_n, mu);
      const V3 f_t = capped.f_t;
      // Sliding: the stretch whose scaled spring gives the capped force (LAMMPS: the same rescaling).
      const double inv_p = p > 0 ? 1.0 / p : 0.0;
      const V3 stretch = select(k_t > 0, -(f_t * inv_p + m_e * gamma_t * v_t) / k_t, {0, 0, 0});
      shear = select(capped.sliding, stretch, shear);
      out.force = out.force + f_t;
      out.n_cross_ft = cross(n, f_t);
    }
    return out;
  }
};

}  // namespace silo
