#include "geometry/obstacle.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace silo {

namespace {

constexpr double degree = M_PI / 180;

struct P {
  double x, y;
};

// Counter-clockwise by `degrees` about the obstacle's centre (exact at 0: cos 0 = 1, sin 0 = 0).
P rotated(P p, double degrees) {
  const double c = std::cos(degrees * degree), s = std::sin(degrees * degree);
  return {c * p.x - s * p.y, s * p.x + c * p.y};
}

// Every dispatch on the shape is a switch without a default: a shape added to the enum and not
// placed in one of them is a compile error (-Wswitch), never a silent fall-through to the circle.
[[noreturn]] void unknown_shape(ObstacleShape s) {
  throw std::logic_error("internal: obstacle shape " + std::to_string((int)s) + " has no case");
}

// Whether the outline is a convex polygon (inset_polygon) or curved (a branch of its own).
bool is_polygon(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::circle:
      return false;
    case ObstacleShape::triangle_up:
    case ObstacleShape::triangle_down:
    case ObstacleShape::bar:
      return true;
  }
  unknown_shape(shape);
}

// The polygon through the bump centres (the outline inset by b/2), counter-clockwise, about the
// centre, before rotation; vertices mirror images of each other about x = 0. Empty for the circle.
std::vector<P> inset_polygon(const ObstacleSpec& ob) {
  const double b = ob.bump_diameter;
  switch (ob.shape) {
    case ObstacleShape::triangle_up:
    case ObstacleShape::triangle_down: {
      // Equilateral, side d_o, centre the centroid: the inset triangle's inradius is the outline's less b/2.
      const double r = ob.diameter / (2 * std::sqrt(3.0)) - 0.5 * b, half_side = std::sqrt(3.0) * r;
      const double up = ob.shape == ObstacleShape::triangle_up ? 1 : -1;  // pointing down: turned by 180
      return {{0, up * 2 * r}, {-up * half_side, -up * r}, {up * half_side, -up * r}};
    }
    case ObstacleShape::bar: {
      const double a = 0.5 * (ob.diameter - b), c = 0.5 * (ob.height - b);
      return {{-a, -c}, {a, -c}, {a, c}, {-a, c}};
    }
    case ObstacleShape::circle:
      return {};
  }
  unknown_shape(ob.shape);
}

// The bump centres of one layer in the obstacle's plane, about its centre, rotated.
std::vector<P> layer_centres(const ObstacleSpec& ob) {
  const double db = ob.bump_diameter;
  std::vector<P> out;
  if (!is_polygon(ob.shape)) {  // the circle
    const double ring = 0.5 * (ob.diameter - db);  // radius of the circle through the bump centres
    // Neighbours on a ring touch (or nearly: the arc between centres is at least one bump diameter).
    const int per_ring = std::max(3, (int)std::floor(2 * M_PI * ring / db));
    for (int k = 0; k < per_ring; ++k) {
      // From the lowest point (the h_o reference) round: the layout is mirror-symmetric about x = 0
      // for any bump count (k and per_ring - k are mirror images). Starting at angle 0 with an odd
      // count (the paper's: 101) put the mirror image of every bump onto a gap.
      const double a = -0.5 * M_PI + 2 * M_PI * k / per_ring + ob.rotation * degree;
      out.push_back({ring * std::cos(a), ring * std::sin(a)});
    }
    return out;
  }
  // Along each edge n = floor(L / b) equal intervals (at least b, vertices once, at the edge's
  // start). Weights (n - j) / n and j / n, the same on an edge and its mirror image, keep the
  // layout mirror-symmetric bit for bit at rotation 0.
  const std::vector<P> v = inset_polygon(ob);
  for (size_t i = 0; i < v.size(); ++i) {
    const P a = v[i], b = v[(i + 1) % v.size()];
    const int n = std::max(1, (int)std::floor(std::hypot(b.x - a.x, b.y - a.y) / db));
    for (int j = 0; j < n; ++j) {
      const double wa = double(n - j) / n, wb = double(j) / n;
      out.push_back(rotated({a.x * wa + b.x * wb, a.y * wa + b.y * wb}, ob.rotation));
    }
  }
  return out;
}

// How far below the centre the bumps' envelope reaches (the lowest_point reference).
double lowest_depth(const ObstacleSpec& ob) {
  // The paper's circle at rotation 0 has a bump at the bottom: d_o / 2, as it always was.
  if (ob.shape == ObstacleShape::circle && ob.rotation == 0) return 0.5 * ob.diameter;
  double lowest = INFINITY;
  for (const P& p : layer_centres(ob)) lowest = std::min(lowest, p.y);
  return 0.5 * ob.bump_diameter - lowest;
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

double ObstacleSpec::centre_y() const { return reference == HoReference::lowest_point ? h_o + lowest_depth(*this) : h_o; }

const std::vector<std::string>& obstacle_shape_names() {
  static const std::vector<std::string> names = {"circle", "triangle_up", "triangle_down", "bar"};
  return names;
}

const std::string& shape_name(ObstacleShape shape) { return obstacle_shape_names().at((size_t)shape); }

bool shape_has_height(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::bar:
      return true;
    case ObstacleShape::circle:
    case ObstacleShape::triangle_up:
    case ObstacleShape::triangle_down:
      return false;
  }
  unknown_shape(shape);
}

FixedGrains make_obstacle(const ObstacleSpec& ob, double thickness) {
  FixedGrains f;
  const double db = ob.bump_diameter;
  f.radius = 0.5 * db;
  const std::vector<P> layer = layer_centres(ob);
  // Layers touch across the thickness, the outer ones against the front and rear walls.
  const int layers = std::max(1, (int)std::ceil((thickness - db) / db - 1e-9) + 1);
  const double dz = layers > 1 ? (thickness - db) / (layers - 1) : 0;
  const double yc = ob.centre_y();
  for (int l = 0; l < layers; ++l) {
    const double z = layers > 1 ? 0.5 * db + l * dz : 0.5 * thickness;
    for (const P& p : layer) f.pos.push(Vec3(p.x, yc + p.y, z));
  }
  return f;
}

bool touches_obstacle(const ObstacleSpec& ob, double x, double y, double r) {
  if (!is_polygon(ob.shape)) {  // the circle
    const double dy = y - ob.centre_y(), reach = 0.5 * ob.diameter + r;
    return x * x + dy * dy < reach * reach;
  }
  // The envelope is the inset polygon widened by b/2: inside it, or closer than r + b/2 to an edge.
  const P p{x, y - ob.centre_y()};
  std::vector<P> v = inset_polygon(ob);
  for (P& q : v) q = rotated(q, ob.rotation);
  bool inside = true;
  double dist2 = INFINITY;
  for (size_t i = 0; i < v.size(); ++i) {
    const P a = v[i], b = v[(i + 1) % v.size()];
    const double ex = b.x - a.x, ey = b.y - a.y, px = p.x - a.x, py = p.y - a.y;
    if (ex * py - ey * px < 0) inside = false;  // right of a counter-clockwise edge
    const double t = std::clamp((ex * px + ey * py) / (ex * ex + ey * ey), 0.0, 1.0);
    dist2 = std::min(dist2, (px - t * ex) * (px - t * ex) + (py - t * ey) * (py - t * ey));
  }
  const double reach = r + 0.5 * ob.bump_diameter;
  return inside || dist2 < reach * reach;
}

ObstacleExtent obstacle_extent(const ObstacleSpec& ob) {
  const double yc = ob.centre_y(), rb = 0.5 * ob.bump_diameter;
  if (!is_polygon(ob.shape)) {  // the circle
    const double R = 0.5 * ob.diameter;
    return {-R, R, yc - lowest_depth(ob), yc + R};
  }
  ObstacleExtent e{INFINITY, -INFINITY, INFINITY, -INFINITY};
  for (const P& q : inset_polygon(ob)) {  // a convex polygon's extremes are at its vertices
    const P p = rotated(q, ob.rotation);
    e.x_min = std::min(e.x_min, p.x - rb), e.x_max = std::max(e.x_max, p.x + rb);
    e.y_min = std::min(e.y_min, yc + p.y - rb), e.y_max = std::max(e.y_max, yc + p.y + rb);
  }
  return e;
}

double obstacle_area(const ObstacleSpec& ob) {
  const double d = ob.diameter;
  switch (ob.shape) {
    case ObstacleShape::triangle_up:
    case ObstacleShape::triangle_down:
      return 0.25 * std::sqrt(3.0) * d * d;
    case ObstacleShape::bar:
      return d * ob.height;
    case ObstacleShape::circle:
      return M_PI * 0.25 * d * d;
  }
  unknown_shape(ob.shape);
}

std::optional<ObstacleProblem> obstacle_size_problem(const ObstacleSpec& ob) {
  const double b = ob.bump_diameter, d = ob.diameter;
  switch (ob.shape) {
    case ObstacleShape::circle:
      if (b * 2 > d) return ObstacleProblem{"bump_diameter", "larger than the obstacle's radius"};
      return std::nullopt;
    case ObstacleShape::bar:
      // Each edge of the inset rectangle (d_o - b by height - b) must hold bumps at least b apart.
      if (d < 2 * b)
        return ObstacleProblem{"diameter", "a bar must be at least two bump diameters long (" + fmt(2 * b) + "), got " + fmt(d)};
      if (ob.height < 2 * b)
        return ObstacleProblem{"height", "a bar must be at least two bump diameters high (" + fmt(2 * b) + "), got " +
                                             fmt(ob.height)};
      return std::nullopt;
    case ObstacleShape::triangle_up:
    case ObstacleShape::triangle_down: {
      // The inset triangle's side d_o - sqrt(3) b must hold bumps at least b apart.
      const double min_side = (1 + std::sqrt(3.0)) * b;
      if (d < min_side)
        return ObstacleProblem{"bump_diameter", "too large for a triangle of side " + fmt(d) +
                                                    ": the side must be at least (1 + sqrt 3) bump diameters (" +
                                                    fmt(min_side) + ")"};
      return std::nullopt;
    }
  }
  unknown_shape(ob.shape);
}

}  // namespace silo
