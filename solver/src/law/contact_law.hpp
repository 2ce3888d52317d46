// What a contact law is given and what it answers, and the one join of geometry and law.
//
// Every kind of contact (grain-grain, grain-bump, grain-surface) hands the law one record: the
// overlap, the unit normal, the relative velocity at the contact point, the effective mass and the
// effective radius (ContactPoint). A law (spring_dashpot.hpp, hertz_history.hpp) is a type that owns
// its parameters (their scene keys) and answers, from that record alone: its force (the paper's
// Eqs. 1-2 for the spring-dashpot), its collision time and restitution for an impact, its stored
// energy. No I/O, no globals. A geometry (geometry/) says where a contact is and builds the record;
// join() runs the law on it. A new law is one file plus its line in laws.hpp.
//
// Conventions: n is the unit normal pointing from the other body towards grain i; the force returned
// acts on grain i. The tangential displacement `shear` is the contact's history: it is carried into
// the current tangent plane every step, grows with the tangential slip, and is rescaled when the
// contact slides (Coulomb cap). It is zero while the bodies are apart.
#pragma once

#include "law/vec.hpp"

namespace silo {

// A law's parameter as the scene names it (docs/scene.md): key, member, and whether it must be > 0.
template <class Law>
struct LawParameter {
  const char* key;
  double Law::*value;
  bool positive;
};

// A head-on impact, the case a law's collision time and restitution describe: the effective mass and
// radius of the two bodies (a law whose answer depends on the speed at first touch, like Hertz's,
// takes that speed from its own parameters).
struct Impact {
  double m_e, R_e;
};

namespace law {

// The contact record (docs/extending.md): what every kind of contact hands the law.
struct ContactPoint {
  double overlap;  // delta_n > 0
  V3 n;            // unit normal, from the other body towards grain i
  V3 v_rel;        // velocity of i's contact point relative to the other body's
  double m_e;      // effective mass: m_i m_j / (m_i + m_j); m_i against a fixed body
  double R_e;      // effective radius: R_i R_j / (R_i + R_j); R_i against a surface
};

struct Force {
  V3 force, n_cross_ft;  // n x F_t: the torque on a body touching at distance R along -n is -R (n x F_t)
};

// The tangential history of the laws with history (Eq. 2's delta_t): carried into the current tangent
// plane keeping its length (the contact rolled), then grown by the slip v_t dt. Divisions and roots
// are done on every path and selected after (x * 1.0 == x exactly): a loop cannot be vectorised over
// an operation that might trap on some paths only.
[[gnu::always_inline]] inline V3 carried_history(V3 shear, V3 n, V3 v_t, double dt) {
  const double len0_2 = dot(shear, shear);
  shear = shear - dot(shear, n) * n;
  const double len1_2 = dot(shear, shear);
  const double keep_length = std::sqrt(len0_2 / len1_2);
  shear = shear * (len1_2 > 0 ? keep_length : 1.0);
  return shear + v_t * dt;
}

// Coulomb's cap: a tangential force f_t larger than mu |F_n| scaled down to it; whether it slides.
struct Capped {
  V3 f_t;
  bool sliding;
};
[[gnu::always_inline]] inline Capped coulomb_cap(V3 f_t, double f_n, double mu) {
  const double cap = mu * std::abs(f_n);
  const double ft2 = dot(f_t, f_t);
  const bool sliding = ft2 > cap * cap;
  const double to_cap = cap / std::sqrt(ft2);
  return {f_t * (sliding ? to_cap : 1.0), sliding};
}

// A contact's outcome: the force and torque lever (zero while apart), the history carried (zero while
// apart), the overlap for the tallies (zero while apart).
struct Contact {
  Force f;
  V3 shear;
  double overlap;
  bool touching;
};

// The one join: the law on the record, where the bodies touch; nothing, and no history, where they
// do not. Branch-free (a blend on `touching`): the pair pass runs it on vector lanes.
template <bool Friction, class Law>
[[gnu::always_inline]] inline Contact join(const Law& law, bool touching, ContactPoint c, V3 shear, double dt) {
  const Force f = law.template force<Friction>(c, shear, dt);
  const V3 zero{0, 0, 0};
  return {{select(touching, f.force, zero), select(touching, f.n_cross_ft, zero)},
          Friction ? select(touching, shear, zero) : shear, touching ? c.overlap : 0.0, touching};
}

// Where two spheres touch (the pair pass's gathered inputs): r_ij = x_i - x_j after the periodic
// minimum image, reach = R_i + R_j, dv = v_i - v_j, lever = R_i w_i + R_j w_j (radius-weighted
// spins), m_e and R_e. Returns whether they touch; `c` is the record (meaningless if not). Arguments
// by value: a vectorised loop must not take the address of its locals.
template <bool Friction>
[[gnu::always_inline]] inline bool sphere_sphere(V3 r_ij, double reach, V3 dv, V3 lever, double m_e, double R_e,
                                                 ContactPoint& c) {
  const double r2 = dot(r_ij, r_ij);
  const double inv_r = 1.0 / std::sqrt(r2);
  c.n = r_ij * inv_r;
  c.overlap = reach - r2 * inv_r;  // delta_n = 0.5 (d_i + d_j) - r_ij
  // Velocity of i's contact point relative to j's; without friction only the normal part matters
  // (and rotation is not integrated).
  c.v_rel = Friction ? dv - cross(lever, c.n) : dv;
  c.m_e = m_e;
  c.R_e = R_e;
  return r2 < reach * reach;
}

}  // namespace law

// The same on Eigen vectors, for the tests and benchmarks (the passes call law::join themselves).
struct ContactForce {
  Vec3 force;       // on grain i
  Vec3 n_cross_ft;  // n x F_t
};

// The law's force for a contact given in Eigen vectors (the history updated in place).
template <bool Friction, class Law>
[[gnu::always_inline]] inline ContactForce contact_force(const Law& p, double delta, const Vec3& n, const Vec3& v_rel,
                                                         double m_e, double R_e, Vec3& shear, double dt) {
  law::V3 s = law::v3(shear);
  const law::Force f = p.template force<Friction>(law::ContactPoint{delta, law::v3(n), law::v3(v_rel), m_e, R_e}, s, dt);
  shear = law::eigen(s);
  return {law::eigen(f.force), law::eigen(f.n_cross_ft)};
}

// Grain i against sphere j (another grain, or a fixed bump with v_j = w_j = 0): whether they touch,
// the force on i (out), the history (in place) and the overlap.
template <bool Friction, class Law>
[[gnu::always_inline]] inline bool grain_grain(const Law& p, const Vec3& r_ij, double R_i, double R_j, const Vec3& v_i,
                                               const Vec3& w_i, const Vec3& v_j, const Vec3& w_j, double m_e, Vec3& shear,
                                               double dt, ContactForce& out, double& overlap) {
  using law::v3;
  const law::V3 lever = Friction ? R_i * v3(w_i) + R_j * v3(w_j) : law::V3{0, 0, 0};
  law::ContactPoint c;
  const bool touching = law::sphere_sphere<Friction>(v3(r_ij), R_i + R_j, v3(v_i) - v3(v_j), lever, m_e,
                                                      R_i * R_j / (R_i + R_j), c);
  const law::Contact k = law::join<Friction>(p, touching, c, v3(shear), dt);
  shear = law::eigen(k.shear);
  out = {law::eigen(k.f.force), law::eigen(k.f.n_cross_ft)};
  overlap = k.overlap;
  return touching;
}

}  // namespace silo
