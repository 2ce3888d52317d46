// Moving grains as flat arrays (structure of arrays), indexed by grain, re-sorted by cell at every
// neighbour-list rebuild. `id` is the grain's permanent name; everything that must not depend on
// memory order (force summation, output) is ordered by id.
#pragma once

#include <cstdint>
#include <vector>

#include "law/vec.hpp"

namespace silo {

// A per-grain 3-vector, packed (x, y, z of one grain side by side): a contact reads a partner's
// position, velocity and spin from one cache line each instead of three.
struct VecArray {
  std::vector<double> v;
  void resize(size_t n, double value = 0) { v.assign(3 * n, value); }
  size_t size() const { return v.size() / 3; }
  bool empty() const { return v.empty(); }
  double& x(size_t i) { return v[3 * i]; }
  double& y(size_t i) { return v[3 * i + 1]; }
  double& z(size_t i) { return v[3 * i + 2]; }
  double x(size_t i) const { return v[3 * i]; }
  double y(size_t i) const { return v[3 * i + 1]; }
  double z(size_t i) const { return v[3 * i + 2]; }
  Vec3 get(size_t i) const { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }
  void set(size_t i, const Vec3& a) {
    v[3 * i] = a.x();
    v[3 * i + 1] = a.y();
    v[3 * i + 2] = a.z();
  }
  void push(const Vec3& a) { v.insert(v.end(), {a.x(), a.y(), a.z()}); }
  void zero(size_t i) { v[3 * i] = v[3 * i + 1] = v[3 * i + 2] = 0; }
};

struct Grains {
  std::vector<int64_t> id;
  VecArray pos, vel, omega, force, torque;
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  size_t size() const { return id.size(); }
};

// Fixed grains (the obstacle's bumps), binned once by the neighbour search.
struct FixedGrains {
  VecArray pos;
  double radius = 0;
  std::vector<uint32_t> cell_start, in_cell;  // bumps by cell
  size_t size() const { return pos.size(); }
};

// Apply a permutation (new index k takes old index order[k]) to arrays.
template <class T>
inline void permute(std::vector<T>& a, const std::vector<uint32_t>& order, std::vector<T>& scratch) {
  if (a.empty()) return;
  scratch.resize(a.size());
  for (size_t k = 0; k < order.size(); ++k) scratch[k] = a[order[k]];
  a.swap(scratch);
}
inline void permute(VecArray& a, const std::vector<uint32_t>& order, std::vector<double>& scratch) {
  if (a.empty()) return;
  scratch.resize(a.v.size());
  for (size_t k = 0; k < order.size(); ++k)
    for (int c = 0; c < 3; ++c) scratch[3 * k + c] = a.v[3 * order[k] + c];
  a.v.swap(scratch);
}

}  // namespace silo
