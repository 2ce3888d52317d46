// The contact law of the paper: linear spring-dashpot with tangential history (Silbert et al. 2001).
// One small pure function per interaction: grain-grain, grain-plane, grain-edge. No I/O, no globals.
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

struct SpringDashpot {
  double k_n, gamma_n, k_t, gamma_t, mu;
};

struct ContactForce {
  Vec3 force;       // on grain i
  Vec3 n_cross_ft;  // n x F_t: the torque on a body touching at distance R along -n is -R (n x F_t)
};

// Eqs. (1) and (2) for a contact of overlap delta > 0, normal n, relative velocity v_rel of grain i's
// contact point with respect to the other body's, effective mass m_e.
template <bool Friction>
[[gnu::always_inline]] inline ContactForce spring_dashpot(const SpringDashpot& p, double delta, const Vec3& n, const Vec3& v_rel,
                                   double m_e, Vec3& shear, double dt) {
  const double v_n = v_rel.dot(n);
  // Eq. (1): F_n = k_n delta_n n - m_e gamma_n v_n
  const double f_n = p.k_n * delta - m_e * p.gamma_n * v_n;
  ContactForce out{f_n * n, Vec3::Zero()};
  if constexpr (Friction) {
    const Vec3 v_t = v_rel - v_n * n;
    // Carry the history into the current tangent plane, keeping its length (the contact rolled).
    const double len0_2 = shear.squaredNorm();
    shear -= shear.dot(n) * n;
    const double len1_2 = shear.squaredNorm();
    if (len1_2 > 0) shear *= std::sqrt(len0_2 / len1_2);
    shear += v_t * dt;
    // Eq. (2): F_t = -k_t delta_t - m_e gamma_t v_t, capped at mu |F_n| (Coulomb).
    Vec3 f_t = -p.k_t * shear - m_e * p.gamma_t * v_t;
    const double cap = p.mu * std::abs(f_n);
    const double ft2 = f_t.squaredNorm();
    if (ft2 > cap * cap) {
      f_t *= cap / std::sqrt(ft2);
      // Sliding: the spring stretch consistent with the capped force.
      shear = p.k_t > 0 ? Vec3(-(f_t + m_e * p.gamma_t * v_t) / p.k_t) : Vec3::Zero();
    }
    out.force += f_t;
    out.n_cross_ft = n.cross(f_t);
  }
  return out;
}

// Velocity of grain i's contact point relative to the other body's, for a contact along n.
inline Vec3 contact_velocity(const Vec3& v_i, const Vec3& w_i, double R_i, const Vec3& v_j, const Vec3& w_j,
                             double R_j, const Vec3& n) {
  return v_i - v_j - (R_i * w_i + R_j * w_j).cross(n);
}

// Grain-grain. r_ij = x_i - x_j (after the periodic minimum image). Returns false if not touching.
template <bool Friction>
[[gnu::always_inline]] inline bool grain_grain(const SpringDashpot& p, const Vec3& r_ij, double R_i, double R_j, const Vec3& v_i,
                        const Vec3& w_i, const Vec3& v_j, const Vec3& w_j, double m_e, Vec3& shear, double dt,
                        ContactForce& out, double& overlap) {
  const double r2 = r_ij.squaredNorm(), reach = R_i + R_j;
  if (r2 >= reach * reach) return false;
  const double inv_r = 1.0 / std::sqrt(r2);
  const Vec3 n = r_ij * inv_r;
  overlap = reach - r2 * inv_r;  // delta_n = 0.5 (d_i + d_j) - r_ij
  // Without friction only the normal component matters, and rotation is not integrated.
  const Vec3 v_rel = Friction ? contact_velocity(v_i, w_i, R_i, v_j, w_j, R_j, n) : Vec3(v_i - v_j);
  out = spring_dashpot<Friction>(p, overlap, n, v_rel, m_e, shear, dt);
  return true;
}

// Grain against a fixed plane through `point` with unit normal `normal` pointing into the grain's side.
template <bool Friction>
[[gnu::always_inline]] inline bool grain_plane(const SpringDashpot& p, const Vec3& x, double R, const Vec3& v, const Vec3& w, double m,
                        const Vec3& point, const Vec3& normal, Vec3& shear, double dt, ContactForce& out,
                        double& overlap) {
  const double gap = (x - point).dot(normal);
  if (gap >= R) return false;
  overlap = R - gap;
  out = spring_dashpot<Friction>(p, overlap, normal, Friction ? Vec3(v - R * w.cross(normal)) : v, m, shear, dt);
  return true;
}

// Grain against a fixed straight edge (a line through `point` along the unit vector `axis`), e.g. an
// aperture edge; the normal runs from the nearest point of the line to the grain's centre.
template <bool Friction>
[[gnu::always_inline]] inline bool grain_edge(const SpringDashpot& p, const Vec3& x, double R, const Vec3& v, const Vec3& w, double m,
                       const Vec3& point, const Vec3& axis, Vec3& shear, double dt, ContactForce& out,
                       double& overlap) {
  Vec3 r = x - point;
  r -= r.dot(axis) * axis;
  const double r2 = r.squaredNorm();
  if (r2 >= R * R) return false;
  const double dist = std::sqrt(r2);
  const Vec3 n = r / dist;
  overlap = R - dist;
  out = spring_dashpot<Friction>(p, overlap, n, Friction ? Vec3(v - R * w.cross(n)) : v, m, shear, dt);
  return true;
}

}  // namespace silo
