// The silo's five surfaces from the scene's width, thickness and aperture (scene.hpp): a table of
// placements by name, in surface_names' order.
#include <string>
#include <string_view>

#include "scene/scene.hpp"

namespace silo {

namespace {

// Where each of the silo's surfaces lies, from its size: front z = 0, rear z = t, left x = -W/2,
// right x = +W/2 (each facing the grains), base y = 0 with its aperture |x| < D/2 (the slot's rims
// along z).
struct Placement {
  const char* name;
  Plane (*place)(const SiloSpec&);
};
constexpr Placement placements[] = {
    {"front", [](const SiloSpec&) { return Plane{Vec3::Zero(), Vec3::UnitZ()}; }},
    {"rear", [](const SiloSpec& s) { return Plane{Vec3(0, 0, s.thickness), -Vec3::UnitZ()}; }},
    {"left", [](const SiloSpec& s) { return Plane{Vec3(-0.5 * s.width, 0, 0), Vec3::UnitX()}; }},
    {"right", [](const SiloSpec& s) { return Plane{Vec3(0.5 * s.width, 0, 0), -Vec3::UnitX()}; }},
    {"base",
     [](const SiloSpec& s) { return Plane{Vec3::Zero(), Vec3::UnitY(), 0.5 * s.aperture, Vec3::UnitX(), Vec3::UnitZ()}; }},
};
static_assert(sizeof(placements) / sizeof(placements[0]) == surface_count, "a placement for each of surface_names");

constexpr bool same_names() {
  for (int k = 0; k < surface_count; ++k)
    if (std::string_view(placements[k].name) != surface_names[k]) return false;
  return true;
}
static_assert(same_names(), "placements in surface_names' order");

}  // namespace

std::vector<Surface> silo_surfaces(const Scene& sc) {
  std::vector<Surface> out;
  for (const SurfaceSpec& sp : sc.surfaces) {
    int k = 0;
    while (k < surface_count && sp.name != surface_names[k]) ++k;
    if (k == surface_count) throw InputError(sc.source + ": surfaces." + sp.name + ": not a surface of the silo");
    out.push_back({sp.name, placements[k].place(sc.silo), sp.law, sp.motion});
  }
  return out;
}

}  // namespace silo
