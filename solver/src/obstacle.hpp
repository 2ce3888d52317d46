// The bumpy cylindrical obstacle: fixed grains of diameter bump_diameter on a circle whose outer
// envelope has diameter d_o, in layers across the thickness (our reading of the paper's Sec. 2).
#pragma once

#include "neighbour.hpp"
#include "scene.hpp"

namespace silo {

FixedGrains make_obstacle(const ObstacleSpec& ob, double thickness);

// True if a grain of radius r centred at (x, y) reaches into the obstacle's envelope (the solid
// cylinder of diameter d_o): used to keep the fill and the carving clear of it.
bool touches_obstacle(const ObstacleSpec& ob, double x, double y, double r);

}  // namespace silo
