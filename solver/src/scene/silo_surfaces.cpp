// The silo's five surfaces from the scene's width, thickness and aperture (scene.hpp).
#include "scene/scene.hpp"

namespace silo {

std::vector<Surface> silo_surfaces(const Scene& sc) {
  const double t = sc.silo.thickness, hw = 0.5 * sc.silo.width;
  std::vector<Surface> out;
  for (const SurfaceSpec& sp : sc.surfaces) {
    Plane p;
    if (sp.name == "front") p = {Vec3::Zero(), Vec3::UnitZ()};
    else if (sp.name == "rear") p = {Vec3(0, 0, t), -Vec3::UnitZ()};
    else if (sp.name == "left") p = {Vec3(-hw, 0, 0), Vec3::UnitX()};
    else if (sp.name == "right") p = {Vec3(hw, 0, 0), -Vec3::UnitX()};
    else if (sp.name == "base") p = {Vec3::Zero(), Vec3::UnitY(), 0.5 * sc.silo.aperture, Vec3::UnitX(), Vec3::UnitZ()};
    else throw InputError(sc.source + ": surfaces." + sp.name + ": not a surface of the silo");
    out.push_back({sp.name, p, sp.law});
  }
  return out;
}

}  // namespace silo
