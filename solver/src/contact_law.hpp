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

// The law itself, on a plain 3-vector of doubles, branch-free: the pair pass runs it on vector lanes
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

// Eqs. (1) and (2) for a contact of overlap delta, normal n, relative velocity v_rel of grain i's
// contact point with respect to the other body's, effective mass m_e.
template <bool Friction>
[[gnu::always_inline]] inline Force spring_dashpot(const SpringDashpot& p, double delta, V3 n, V3 v_rel, double m_e,
                                                   V3& shear, double dt) {
  const double v_n = dot(v_rel, n);
  // Eq. (1): F_n = k_n delta_n n - m_e gamma_n v_n
  const double f_n = p.k_n * delta - m_e * p.gamma_n * v_n;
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
    V3 f_t = -p.k_t * shear - m_e * p.gamma_t * v_t;
    const double cap = p.mu * std::abs(f_n);
    const double ft2 = dot(f_t, f_t);
    const bool sliding = ft2 > cap * cap;
    const double to_cap = cap / std::sqrt(ft2);
    f_t = f_t * (sliding ? to_cap : 1.0);
    // Sliding: the spring stretch consistent with the capped force.
    const V3 stretch = select(p.k_t > 0, -(f_t + m_e * p.gamma_t * v_t) / p.k_t, {0, 0, 0});
    shear = select(sliding, stretch, shear);
    out.force = out.force + f_t;
    out.n_cross_ft = cross(n, f_t);
  }
  return out;
}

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

template <bool Friction>
[[gnu::always_inline]] inline Contact grain_grain(const SpringDashpot& p, V3 r_ij, double reach, V3 dv, V3 lever, double m_e,
                                                  V3 shear, double dt) {
  const double r2 = dot(r_ij, r_ij);
  const bool touching = r2 < reach * reach;
  const double inv_r = 1.0 / std::sqrt(r2);
  const V3 n = r_ij * inv_r;
  const double delta = reach - r2 * inv_r;  // delta_n = 0.5 (d_i + d_j) - r_ij
  // Velocity of i's contact point relative to j's; without friction only the normal part matters
  // (and rotation is not integrated).
  const V3 v_rel = Friction ? dv - cross(lever, n) : dv;
  const Force f = spring_dashpot<Friction>(p, delta, n, v_rel, m_e, shear, dt);
  const V3 zero{0, 0, 0};
  return {{select(touching, f.force, zero), select(touching, f.n_cross_ft, zero)},
          Friction ? select(touching, shear, zero) : shear, touching ? delta : 0.0, touching};
}

}  // namespace law

// The same law on Eigen vectors, for the per-grain passes (obstacle, walls) and the tests.
struct ContactForce {
  Vec3 force;       // on grain i
  Vec3 n_cross_ft;  // n x F_t: the torque on a body touching at distance R along -n is -R (n x F_t)
};

template <bool Friction>
[[gnu::always_inline]] inline ContactForce spring_dashpot(const SpringDashpot& p, double delta, const Vec3& n, const Vec3& v_rel,
                                                          double m_e, Vec3& shear, double dt) {
  law::V3 s = law::v3(shear);
  const law::Force f = law::spring_dashpot<Friction>(p, delta, law::v3(n), law::v3(v_rel), m_e, s, dt);
  shear = law::eigen(s);
  return {law::eigen(f.force), law::eigen(f.n_cross_ft)};
}

// Grain-grain, as law::grain_grain.
template <bool Friction>
[[gnu::always_inline]] inline bool grain_grain(const SpringDashpot& p, const Vec3& r_ij, double R_i, double R_j, const Vec3& v_i,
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
