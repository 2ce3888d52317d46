// Vectors for the contact laws: Eigen's for the per-grain passes and the tests, and a plain 3-vector
// of doubles for the law itself.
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

}  // namespace law

}  // namespace silo
