// The bumpy obstacle: fixed grains of diameter bump_diameter whose outer envelope is the shape's outline
// (circle, triangle or bar; reproduction notes, "Beyond the paper"), in layers across the thickness.
// The one place the outline is generated: the layout, the fill's clearance and the scene's validation
// all come from here. Adding a shape: its enum value and its name and outline (here).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "law/laws.hpp"
#include "particles/grains.hpp"

namespace silo {

enum class HoReference { lowest_point, centre };

// The obstacle's outline (obstacle.cpp lays the bumps on it): the paper's circle and the shapes of
// Endo, Reddy & Katsuragi (2017), all diameter wide across x before rotation.
enum class ObstacleShape { circle, triangle_up, triangle_down, bar };

// The obstacle as a scene gives it (scene.cpp parses it, docs/scene.md).
struct ObstacleSpec {
  ObstacleShape shape = ObstacleShape::circle;
  double diameter = 10, h_o = 5;  // d_o: circle's diameter, triangle's side, bar's length
  double height = 0;              // the bar's (0 for the other shapes)
  double rotation = 0;            // degrees about z, counter-clockwise, about the centre
  HoReference reference = HoReference::lowest_point;
  double bump_diameter = 0.3;
  LawSpec law;  // the bumps' law: the grains' with the obstacle's overrides (at least mu)
  // Height of the centre (circle: axis; triangle: centroid; bar: its centre) above the outlet plane;
  // for lowest_point, such that the bumps' envelope reaches down to h_o (obstacle.cpp: the outline's).
  double centre_y() const;
};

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
