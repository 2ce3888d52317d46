// Surfaces: what a grain touches that is not another moving grain. A surface says where a contact
// is (overlap and normal; it is fixed, so its contact point does not move) and makes the contact
// record (surface_record); the law says what force it gives, law::join runs it (contact_law.hpp),
// forces.cpp for every surface. The obstacle's bumps are the third kind: fixed grains.
#pragma once

#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "law/contact_law.hpp"
#include "law/laws.hpp"

namespace silo {

// Where a grain of radius R touches a surface: overlap > 0 and the unit normal from the surface
// towards the grain's centre.
struct SurfaceContact {
  double overlap;
  Vec3 normal;
};

// A straight line through `point` along the unit vector `axis` (an aperture's rim): the normal runs
// from the nearest point of the line to the grain's centre.
struct Line {
  Vec3 point, axis;
  [[gnu::always_inline]] bool contact(const Vec3& x, double R, SurfaceContact& c) const {
    Vec3 r = x - point;
    r -= r.dot(axis) * axis;
    const double r2 = r.squaredNorm();
    if (r2 >= R * R) return false;
    const double dist = std::sqrt(r2);
    c = {R - dist, r / dist};
    return true;
  }
};

// A plane through `point` with unit `normal` towards the grains: one-sided (a wall). With an
// aperture (half_aperture > 0) it is the base: a slot |(x - point) . across| < half_aperture cut
// through it, the slot's rims lines perpendicular to `across` in the plane, and both faces solid (a
// grain that fell through the aperture is pushed away from below); closed (the fill's), it is the
// same two-sided plane without the slot.
struct Plane {
  Vec3 point, normal;
  double half_aperture = 0;
  Vec3 across = Vec3::Zero(), rim_axis = Vec3::Zero();

  [[gnu::always_inline]] bool contact(const Vec3& x, double R, bool aperture_open, SurfaceContact& c) const {
    const double gap = (x - point).dot(normal);
    if (half_aperture == 0) {
      if (gap >= R) return false;
      c = {R - gap, normal};
      return true;
    }
    if (!(std::abs(gap) < R)) return false;
    const double along = (x - point).dot(across);
    if (!aperture_open || std::abs(along) >= half_aperture) {
      // The face the grain is on; n - 2 n is -n with +0 for zero components, as a literal would be.
      const Vec3 n = gap >= 0 ? normal : Vec3(normal - 2.0 * normal);
      const double g = (x - point).dot(n);
      if (g >= R) return false;
      c = {R - g, n};
      return true;
    }
    // Inside the slot: the nearer rim.
    return Line{point + (along > 0 ? half_aperture : -half_aperture) * across, rim_axis}.contact(x, R, c);
  }
};

// A Plane whose normal is a coordinate axis (+-e_Axis), with the aperture's slot (if any) across axis
// Across: the same geometry with the axes known to the compiler, so that the dot products and the
// law's projections on the normal reduce to one component (the silo's walls and base are such
// planes; a pass specialised on it is about twice as fast as the generic one, measured). The same
// operations on the same values as Plane::contact, hence the same bits.
template <int Axis, int Sign, int Across = -1>
struct AxisPlane {
  static_assert(Axis >= 0 && Axis < 3 && (Sign == 1 || Sign == -1) && Across < 3 && Across != Axis);
  static constexpr int axis = Axis, across = Across < 0 ? 0 : Across;
  static constexpr bool has_aperture = Across >= 0;
  double at = 0, half_aperture = 0, across_at = 0;
  AxisPlane() = default;
  explicit AxisPlane(const Plane& p)
      : at(p.point[Axis]), half_aperture(p.half_aperture), across_at(Across >= 0 ? p.point[Across < 0 ? 0 : Across] : 0) {}
  // The normal as Plane holds it: +e_Axis, or -e_Axis with -0 components (-Vec3::UnitZ()).
  static Vec3 normal() { return Sign > 0 ? Vec3(Vec3::Unit(Axis)) : Vec3(-Vec3::Unit(Axis)); }
  [[gnu::always_inline]] bool matches(const Plane& p) const { return p.normal == normal(); }

  // The signed distance of a point x from the plane, along its normal.
  [[gnu::always_inline]] double gap(const Vec3& x) const { return Sign > 0 ? x[Axis] - at : at - x[Axis]; }
  // How far a grain centred at x is from every point of the surface, at least: a grain of radius R whose
  // clearance is at least R does not touch it (contact() is false). A wall's gap; the gap's size for a
  // plane with an aperture (both faces solid, the rims in the plane). `wrap` maps the gap to its periodic
  // minimum image where the plane's axis is periodic.
  template <class Wrap>
  [[gnu::always_inline]] double clearance(const Vec3& x, Wrap&& wrap) const {
    const double g = wrap(gap(x));
    return Across < 0 ? g : std::abs(g);
  }

  [[gnu::always_inline]] bool contact(const Vec3& x, double R, bool aperture_open, SurfaceContact& c) const {
    const double gap = this->gap(x);
    if constexpr (Across < 0) {
      if (gap >= R) return false;
      c = {R - gap, normal()};
      return true;
    } else {
      if (!(std::abs(gap) < R)) return false;
      const double along = x[Across] - across_at;
      if (!aperture_open || std::abs(along) >= half_aperture) {
        // The face the grain is on (Plane: n - 2 n for the lower face).
        const Vec3 n = gap >= 0 ? normal() : Vec3(normal() - 2.0 * normal());
        const double g = gap >= 0 ? gap : -gap;
        if (g >= R) return false;
        c = {R - g, n};
        return true;
      }
      constexpr int rim = 3 - Axis - Across;
      Vec3 point = Vec3::Zero();
      point[Axis] = at;
      point[Across] = across_at + (along > 0 ? half_aperture : -half_aperture);
      return Line{point, Vec3::Unit(rim)}.contact(x, R, c);
    }
  }
};

// Whether plane p is the geometry of kind Kind (a Plane is any plane).
template <class Kind>
bool is_kind(const Plane& p) {
  if constexpr (std::is_same_v<Kind, Plane>) {
    return true;
  } else {
    if (p.normal != Kind::normal() || (p.half_aperture > 0) != Kind::has_aperture) return false;
    return !Kind::has_aperture ||
           (p.across == Vec3::Unit(Kind::across) && p.rim_axis == Vec3::Unit(3 - Kind::axis - Kind::across));
  }
}

// The silo's walls and base as the compiler knows them: front, rear, left, right, base.
using SiloWalls = std::tuple<AxisPlane<2, 1>, AxisPlane<2, -1>, AxisPlane<0, 1>, AxisPlane<0, -1>, AxisPlane<1, 1, 0>>;

// How a surface moves: an oscillation along its own normal, u(t) = A sin(2 pi f t), its velocity
// u'(t) = 2 pi f A cos(2 pi f t) (a vibrating base: Gamma = A (2 pi f)^2 / g). A = 0: still, the default.
struct SurfaceMotion {
  double amplitude = 0, frequency = 0;
  bool moving() const { return amplitude > 0; }
  double offset(double t) const { return amplitude * std::sin(2 * M_PI * frequency * t); }
  double speed(double t) const { return 2 * M_PI * frequency * amplitude * std::cos(2 * M_PI * frequency * t); }
  bool operator==(const SurfaceMotion& o) const { return amplitude == o.amplitude && frequency == o.frequency; }
};

// A surface of the scene: its name (the scene's key, the state file's), where it is (at rest), its
// law and its motion.
struct Surface {
  std::string name;
  Plane shape;
  LawSpec law;
  SurfaceMotion motion;
  // Where it is at time t: moved along its normal by the motion's offset (itself if still).
  Plane at(double t) const {
    Plane p = shape;
    if (motion.moving()) p.point = shape.point + motion.offset(t) * shape.normal;
    return p;
  }
  // Its velocity at time t (zero if still): the contact point's, for the relative velocity.
  Vec3 velocity(double t) const { return motion.moving() ? Vec3(motion.speed(t) * shape.normal) : Vec3::Zero(); }
};

// The kinds of a tuple built from the surfaces' planes, and whether the planes are of those kinds.
template <class Kinds, size_t... I>
Kinds kinds_of(const std::vector<Surface>& s, std::index_sequence<I...>) {
  return Kinds{std::tuple_element_t<I, Kinds>(s[I].shape)...};
}
template <class Kinds, size_t... I>
bool are_kinds(const std::vector<Surface>& s, std::index_sequence<I...>) {
  return s.size() == sizeof...(I) && (is_kind<std::tuple_element_t<I, Kinds>>(s[I].shape) && ...);
}

// Where the walls are along each axis: the planes of the one-sided coordinate-plane surfaces (a
// grain's centre lies in lo[a] + R .. hi[a] - R); +-infinity where no wall bounds the axis. The
// base, open below through its aperture, bounds nothing. What the fill places grains between and
// what a state's positions are checked against.
struct WallSpan {
  double lo[3], hi[3];
};
WallSpan wall_span(const std::vector<Surface>& surfaces);


// The contact record of a grain (radius R, velocity v, spin w, mass m) at a surface's contact c:
// the surface is fixed, so the relative velocity is the grain's contact point's, v - R w x n; the
// effective mass is the grain's, the effective radius its own (a plane's is infinite).
template <bool Friction>
[[gnu::always_inline]] inline law::ContactPoint surface_record(const SurfaceContact& c, double R, const Vec3& v,
                                                               const Vec3& w, double m) {
  return {c.overlap, law::v3(c.normal), law::v3(Friction ? Vec3(v - R * w.cross(c.normal)) : v), m, R};
}

}  // namespace silo
