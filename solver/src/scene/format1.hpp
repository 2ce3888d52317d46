// Scene format 1 (docs/scene.md), still read: what differs from format 2 is parsed here, apart.
#pragma once

#include <vector>

#include "law/laws.hpp"
#include "scene/scene.hpp"
#include "scene/yaml_section.hpp"

namespace silo {

// walls: {front, rear, side, base}: a friction coefficient per wall, the side walls sharing one,
// the grains' law otherwise; the silo's surfaces in surface_names' order.
std::vector<SurfaceSpec> format1_surfaces(Section& walls, const LawSpec& contact);

}  // namespace silo
