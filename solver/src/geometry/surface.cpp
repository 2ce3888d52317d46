#include "geometry/surface.hpp"

#include <algorithm>
#include <cmath>


namespace silo {

WallSpan wall_span(const std::vector<Surface>& surfaces) {
  WallSpan w{{-INFINITY, -INFINITY, -INFINITY}, {INFINITY, INFINITY, INFINITY}};
  for (const Surface& s : surfaces) {
    const Plane& p = s.shape;
    if (p.half_aperture > 0) continue;
    for (int a = 0; a < 3; ++a) {
      if (p.normal == Vec3(Vec3::Unit(a))) w.lo[a] = std::max(w.lo[a], p.point[a]);
      if (p.normal == Vec3(-Vec3::Unit(a))) w.hi[a] = std::min(w.hi[a], p.point[a]);
    }
  }
  return w;
}

}  // namespace silo
