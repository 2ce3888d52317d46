// The bumpy obstacle: fixed grains of diameter bump_diameter whose outer envelope is the shape's outline
// (circle, triangle or bar; reproduction notes, "Beyond the paper"), in layers across the thickness.
// The one place the outline is generated: the layout, the fill's clearance and the scene's validation
// all come from here. Adding a shape: its enum value (scene.hpp), its name and outline (here).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "neighbour.hpp"
#include "scene.hpp"

namespace silo {

// The shapes' names in scene files and outputs, in the enum's order.
const std::vector<std::string>& obstacle_shape_names();
const std::string& shape_name(ObstacleShape shape);
bool shape_has_height(ObstacleShape shape);  // the bar's second dimension (obstacle.height)

FixedGrains make_obstacle(const ObstacleSpec& ob, double thickness);

// True if a grain of radius r centred at (x, y) reaches into the obstacle's envelope (the solid
// outline): used to keep the fill and the carving clear of it.
bool touches_obstacle(const ObstacleSpec& ob, double x, double y, double r);

// The bounding box of the bumps' envelope in the silo's (x, y), after rotation (circle: of the
// circle of diameter d_o, as the paper's validation had it).
struct ObstacleExtent {
  double x_min, x_max, y_min, y_max;
};
ObstacleExtent obstacle_extent(const ObstacleSpec& ob);

// Area of the outline across the silo (the capacity check).
double obstacle_area(const ObstacleSpec& ob);

// A bump too large for the shape to be laid with neighbours at least a bump diameter apart, as
// {key under obstacle., what}; none if the shape fits.
struct ObstacleProblem {
  std::string key, what;
};
std::optional<ObstacleProblem> obstacle_size_problem(const ObstacleSpec& ob);

}  // namespace silo
