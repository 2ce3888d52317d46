#include "obstacle.hpp"

#include <cmath>

namespace silo {

FixedGrains make_obstacle(const ObstacleSpec& ob, double thickness) {
  FixedGrains f;
  const double db = ob.bump_diameter;
  f.radius = 0.5 * db;
  const double ring = 0.5 * (ob.diameter - db);  // radius of the circle through the bump centres
  // Neighbours on a ring touch (or nearly: the arc between centres is at least one bump diameter).
  const int per_ring = std::max(3, (int)std::floor(2 * M_PI * ring / db));
  // Layers touch across the thickness, the outer ones against the front and rear walls.
  const int layers = std::max(1, (int)std::ceil((thickness - db) / db - 1e-9) + 1);
  const double dz = layers > 1 ? (thickness - db) / (layers - 1) : 0;
  const double yc = ob.centre_y();
  for (int l = 0; l < layers; ++l) {
    const double z = layers > 1 ? 0.5 * db + l * dz : 0.5 * thickness;
    for (int k = 0; k < per_ring; ++k) {
      // From the lowest point (the h_o reference) round: the layout is mirror-symmetric about x = 0
      // for any bump count (k and per_ring - k are mirror images). Starting at angle 0 with an odd
      // count (the paper's: 101) put the mirror image of every bump onto a gap.
      const double a = -0.5 * M_PI + 2 * M_PI * k / per_ring;
      f.pos.push(Vec3(ring * std::cos(a), yc + ring * std::sin(a), z));
    }
  }
  return f;
}

bool touches_obstacle(const ObstacleSpec& ob, double x, double y, double r) {
  const double dy = y - ob.centre_y(), reach = 0.5 * ob.diameter + r;
  return x * x + dy * dy < reach * reach;
}

}  // namespace silo
