// Moving grains as flat arrays (structure of arrays), indexed by grain, re-sorted by cell at every
// neighbour-list rebuild. `id` is the grain's permanent name; everything that must not depend on
// memory order (force summation, output) is ordered by id.
#pragma once

#include <cstdint>
#include <vector>

#include "contact_law.hpp"

namespace silo {

// Three components of a per-grain vector, stored as separate arrays.
struct VecArray {
  std::vector<double> x, y, z;
  void resize(size_t n, double v = 0) {
    x.assign(n, v);
    y.assign(n, v);
    z.assign(n, v);
  }
  Vec3 get(size_t i) const { return {x[i], y[i], z[i]}; }
  void set(size_t i, const Vec3& v) {
    x[i] = v.x();
    y[i] = v.y();
    z[i] = v.z();
  }
  void zero(size_t i) { x[i] = y[i] = z[i] = 0; }
  bool empty() const { return x.empty(); }
};

struct Grains {
  std::vector<int64_t> id;
  VecArray pos, vel, omega, force, torque;
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  size_t size() const { return id.size(); }
};

// Apply a permutation (new index k takes old index order[k]) to arrays.
template <class T>
inline void permute(std::vector<T>& a, const std::vector<uint32_t>& order, std::vector<T>& scratch) {
  if (a.empty()) return;
  scratch.resize(a.size());
  for (size_t k = 0; k < order.size(); ++k) scratch[k] = a[order[k]];
  a.swap(scratch);
}
inline void permute(VecArray& v, const std::vector<uint32_t>& order, std::vector<double>& scratch) {
  permute(v.x, order, scratch);
  permute(v.y, order, scratch);
  permute(v.z, order, scratch);
}

}  // namespace silo
