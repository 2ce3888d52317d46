// The obstacle's shapes (circle, triangle up and down, bar; reproduction notes "Beyond the paper"):
// the bump layout against the outline rule, the scene's refusals by the real extent of the bumps'
// envelope, and a grain bouncing off a triangle's apex and a bar's corner (label `physics`).
//
// The outlines here are built from the shapes' own geometry (side, height, centroid), not from
// obstacle.cpp's inset polygon, so the layout is checked against the rule, not against itself.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "fixture.hpp"
#include "geometry/obstacle.hpp"
#include "stages/stages.hpp"

using namespace silo;
using namespace silo::test;

namespace {

const bool one_thread = (omp_set_num_threads(1), true);  // one-grain scenes: threads only add waiting

constexpr double b = 0.3;  // the paper's bump diameter
const std::vector<ObstacleShape> all_shapes = {ObstacleShape::circle, ObstacleShape::triangle_up,
                                               ObstacleShape::triangle_down, ObstacleShape::bar};

ObstacleSpec spec(ObstacleShape shape, double d_o, double h_o, HoReference ref = HoReference::lowest_point,
                  double rotation = 0, double height = 2) {
  ObstacleSpec ob;
  ob.shape = shape;
  ob.diameter = d_o;
  ob.height = shape == ObstacleShape::bar ? height : 0;
  ob.h_o = h_o;
  ob.reference = ref;
  ob.rotation = rotation;
  ob.bump_diameter = b;
  return ob;
}

std::vector<Vec3> bumps_of(const FixedGrains& f) {
  std::vector<Vec3> p;
  for (size_t i = 0; i < f.size(); ++i) p.push_back(f.pos.get(i));
  return p;
}

// One layer: a silo one bump thick.
std::vector<Vec3> layer_of(const ObstacleSpec& ob) { return bumps_of(make_obstacle(ob, b)); }

Vec3 mean_of(const std::vector<Vec3>& p) {
  Vec3 m = Vec3::Zero();
  for (const auto& q : p) m += q;
  return m / (double)p.size();
}

// The largest distance from a point of `a` (mapped by `image`) to the nearest point of `b`.
template <class F>
double set_miss(const std::vector<Vec3>& a, const std::vector<Vec3>& bs, F image) {
  double worst = 0;
  for (const auto& p : a) {
    double best = INFINITY;
    for (const auto& q : bs) best = std::min(best, (image(p) - q).norm());
    worst = std::max(worst, best);
  }
  return worst;
}
double mirror_miss(const std::vector<Vec3>& p) {
  return set_miss(p, p, [](const Vec3& q) { return Vec3(-q.x(), q.y(), q.z()); });
}

// The outline (the outer envelope the scene names) as a counter-clockwise polygon about the origin,
// unrotated: a triangle of side d_o about its centroid, a bar d_o x height about its centre.
std::vector<Vec3> outline(const ObstacleSpec& ob) {
  const double d = ob.diameter;
  if (ob.shape == ObstacleShape::bar)
    return {Vec3(-d / 2, -ob.height / 2, 0), Vec3(d / 2, -ob.height / 2, 0), Vec3(d / 2, ob.height / 2, 0),
            Vec3(-d / 2, ob.height / 2, 0)};
  const double R = d / std::sqrt(3.0), r = R / 2;  // circumradius, inradius
  std::vector<Vec3> v = {Vec3(0, R, 0), Vec3(-d / 2, -r, 0), Vec3(d / 2, -r, 0)};
  if (ob.shape == ObstacleShape::triangle_down)
    for (auto& p : v) p = -p;
  return v;
}

// Signed distance from p to the line of the convex polygon's edge i (positive inside), and to the
// polygon's boundary.
double edge_distance(const std::vector<Vec3>& poly, size_t i, const Vec3& p) {
  const Vec3 a = poly[i], e = poly[(i + 1) % poly.size()] - a;
  return (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / e.norm();
}
double inside_distance(const std::vector<Vec3>& poly, const Vec3& p) {
  double d = INFINITY;
  for (size_t i = 0; i < poly.size(); ++i) d = std::min(d, edge_distance(poly, i, p));
  return d;
}

Vec3 unrotate(const Vec3& p, const Vec3& centre, double degrees) {
  const double a = -degrees * M_PI / 180, x = p.x() - centre.x(), y = p.y() - centre.y();
  return Vec3(std::cos(a) * x - std::sin(a) * y, std::sin(a) * x + std::cos(a) * y, p.z());
}

}  // namespace

// --- the layout ------------------------------------------------------------------------------------

// Bump counts: circle floor(2 pi (d_o - b) / 2 / b) (the paper's 101); triangle 3 floor((d_o - sqrt 3 b) / b)
// (the inset triangle's side; 93 for d_o = 10); bar 2 floor((d_o - b) / b) + 2 floor((h - b) / b) (74 for 10 x 2).
TEST(ObstacleShapes, BumpCountsFollowTheRule) {
  const std::vector<std::pair<ObstacleShape, size_t>> cases = {
      {ObstacleShape::circle, 101}, {ObstacleShape::triangle_up, 93}, {ObstacleShape::triangle_down, 93}, {ObstacleShape::bar, 74}};
  for (const auto& [shape, count] : cases) {
    const ObstacleSpec ob = spec(shape, 10, 5);
    size_t rule = 0;
    if (shape == ObstacleShape::circle) rule = (size_t)std::floor(2 * M_PI * 0.5 * (10 - b) / b);
    if (shape == ObstacleShape::triangle_up || shape == ObstacleShape::triangle_down)
      rule = 3 * (size_t)std::floor((10 - std::sqrt(3.0) * b) / b);
    if (shape == ObstacleShape::bar) rule = 2 * (size_t)std::floor((10 - b) / b) + 2 * (size_t)std::floor((2 - b) / b);
    EXPECT_EQ(rule, count) << shape_name(shape);
    EXPECT_EQ(layer_of(ob).size(), count) << shape_name(shape);
    // Layers across the thickness as for the circle: (1.2 - b) / b + 1 = 4.
    EXPECT_EQ(make_obstacle(ob, 1.2).size(), 4 * count) << shape_name(shape);
  }
}

// Within a layer every bump's nearest neighbour lies at least b away (no overlapping bumps) and at most
// the rule's spacing L / floor(L / b) of the longest-spaced edge: triangle side 9.48 / 31 = 0.3058, bar
// 9.7 / 32 and 1.7 / 5 = 0.34 (< 1.5 b); circle 2 r sin(pi / 101). At a rotation too.
TEST(ObstacleShapes, NeighboursAtLeastABumpApartAndEvenlySpaced) {
  for (const ObstacleShape shape : all_shapes) {
    for (const double rotation : {0.0, 17.0}) {
      const ObstacleSpec ob = spec(shape, 10, 5, HoReference::lowest_point, rotation);
      const auto p = layer_of(ob);
      double lo = INFINITY, hi = 0;
      for (size_t i = 0; i < p.size(); ++i) {
        double nn = INFINITY;
        for (size_t j = 0; j < p.size(); ++j)
          if (j != i) nn = std::min(nn, (p[i] - p[j]).norm());
        lo = std::min(lo, nn), hi = std::max(hi, nn);
      }
      double spacing = 0;  // the rule's largest interval
      if (shape == ObstacleShape::circle) spacing = 2 * 4.85 * std::sin(M_PI / 101);
      if (shape == ObstacleShape::triangle_up || shape == ObstacleShape::triangle_down)
        spacing = (10 - std::sqrt(3.0) * b) / 31;
      if (shape == ObstacleShape::bar) spacing = 1.7 / 5;
      std::printf("[measured] %s at %g deg: %zu bumps, nearest neighbour %.6f .. %.6f (rule's largest %.6f)\n",
                  shape_name(shape).c_str(), rotation, p.size(), lo, hi, spacing);
      EXPECT_GE(lo, b - 1e-12) << shape_name(shape);
      EXPECT_NEAR(hi, spacing, 1e-12) << shape_name(shape);
      EXPECT_LE(hi, 1.5 * b) << shape_name(shape);
    }
  }
}

// The outline is the bumps' outer envelope: every bump centre lies b/2 inside it (its envelope touches the
// outline), and every edge of the outline is touched. The outline is placed at the bumps' mean (the
// centroid: each shape's layout has its shape's symmetry), so this also checks where the centre is.
TEST(ObstacleShapes, BumpsTouchTheOutlineFromInside) {
  for (const ObstacleShape shape : all_shapes) {
    for (const double rotation : {0.0, 17.0, 180.0}) {
      const ObstacleSpec ob = spec(shape, 10, 5, HoReference::lowest_point, rotation);
      const auto p = layer_of(ob);
      const Vec3 c = mean_of(p);
      EXPECT_NEAR(c.x(), 0.0, 1e-12) << shape_name(shape) << ": centred on the silo's axis";
      double worst = 0;
      if (shape == ObstacleShape::circle) {
        for (const auto& q : p) worst = std::max(worst, std::abs(0.5 * ob.diameter - (q - c).norm() - 0.5 * b));
      } else {
        const auto poly = outline(ob);
        std::vector<int> touched(poly.size(), 0);
        for (const auto& q : p) {
          const Vec3 u = unrotate(q, c, rotation);
          worst = std::max(worst, std::abs(inside_distance(poly, u) - 0.5 * b));
          for (size_t i = 0; i < poly.size(); ++i)
            if (std::abs(edge_distance(poly, i, u) - 0.5 * b) < 1e-12) touched[i] = 1;
        }
        for (size_t i = 0; i < poly.size(); ++i) EXPECT_TRUE(touched[i]) << shape_name(shape) << ": edge " << i;
      }
      EXPECT_LT(worst, 1e-12) << shape_name(shape) << " at " << rotation << " deg: a bump not b/2 inside the outline";
    }
  }
}

// h_o: for lowest_point the bumps' envelope reaches down to exactly h_o (lowest centre - b/2), at any
// rotation; for centre the centre (circle's axis, triangle's centroid, bar's centre) is at h_o. For
// triangle_up (lowest_point) the centroid lies the outline's inradius d_o / (2 sqrt 3) above h_o, for
// triangle_down twice the inset inradius plus b/2; the bar its half height.
TEST(ObstacleShapes, HoReferences) {
  for (const ObstacleShape shape : all_shapes) {
    for (const double rotation : {0.0, 17.0, 90.0}) {
      const ObstacleSpec low = spec(shape, 10, 5, HoReference::lowest_point, rotation);
      const auto p = layer_of(low);
      double lowest = INFINITY;
      for (const auto& q : p) lowest = std::min(lowest, q.y() - 0.5 * b);
      EXPECT_NEAR(lowest, 5.0, 1e-12) << shape_name(shape) << " at " << rotation << " deg";
      EXPECT_NEAR(obstacle_extent(low).y_min, 5.0, 1e-12) << shape_name(shape);
      const ObstacleSpec centre = spec(shape, 10, 12, HoReference::centre, rotation);
      const Vec3 c = mean_of(layer_of(centre));
      EXPECT_NEAR(c.x(), 0.0, 1e-12) << shape_name(shape);
      EXPECT_NEAR(c.y(), 12.0, 1e-12) << shape_name(shape);
      EXPECT_EQ(centre.centre_y(), 12.0);
    }
  }
  const double inradius = 10 / (2 * std::sqrt(3.0));
  EXPECT_NEAR(spec(ObstacleShape::triangle_up, 10, 5).centre_y(), 5 + inradius, 1e-12);
  EXPECT_NEAR(spec(ObstacleShape::triangle_down, 10, 5).centre_y(), 5 + 2 * (inradius - b / 2) + b / 2, 1e-12);
  EXPECT_NEAR(spec(ObstacleShape::bar, 10, 5).centre_y(), 6.0, 1e-12);
  // The paper's circle bit for bit as before: the axis d_o / 2 above h_o.
  EXPECT_EQ(spec(ObstacleShape::circle, 10, 5).centre_y(), 5 + 0.5 * 10);
}

// The layout's extent (what validation uses) is the bumps' envelope: for the polygons the extremes are at
// vertex bumps, so it equals the bumps' bounding box widened by b/2.
TEST(ObstacleShapes, ExtentIsTheBumpsEnvelope) {
  for (const ObstacleShape shape : {ObstacleShape::triangle_up, ObstacleShape::triangle_down, ObstacleShape::bar}) {
    for (const double rotation : {0.0, 17.0, 90.0, 135.0}) {
      const ObstacleSpec ob = spec(shape, 10, 5, HoReference::lowest_point, rotation);
      double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
      for (const auto& q : layer_of(ob)) {
        x0 = std::min(x0, q.x() - b / 2), x1 = std::max(x1, q.x() + b / 2);
        y0 = std::min(y0, q.y() - b / 2), y1 = std::max(y1, q.y() + b / 2);
      }
      const ObstacleExtent e = obstacle_extent(ob);
      EXPECT_NEAR(e.x_min, x0, 1e-12);
      EXPECT_NEAR(e.x_max, x1, 1e-12);
      EXPECT_NEAR(e.y_min, y0, 1e-12);
      EXPECT_NEAR(e.y_max, y1, 1e-12);
    }
  }
  // the bar turned upright: 2 wide, 10 high
  const ObstacleExtent e = obstacle_extent(spec(ObstacleShape::bar, 10, 5, HoReference::lowest_point, 90));
  EXPECT_NEAR(e.x_max - e.x_min, 2.0, 1e-12);
  EXPECT_NEAR(e.y_max - e.y_min, 10.0, 1e-12);
}

// At rotation 0 every shape is mirror-symmetric about x = 0 (the silo is); a rotation breaks it.
TEST(ObstacleShapes, MirrorSymmetricAtRotationZero) {
  for (const ObstacleShape shape : all_shapes) {
    for (const HoReference ref : {HoReference::lowest_point, HoReference::centre}) {
      for (const double d_o : {10.0, 6.1, 3.0}) {
        const auto p = bumps_of(make_obstacle(spec(shape, d_o, 8, ref), 1.2));
        EXPECT_LT(mirror_miss(p), 1e-12) << shape_name(shape) << ", d_o = " << d_o;
      }
    }
    if (shape != ObstacleShape::circle) {
      EXPECT_GT(mirror_miss(layer_of(spec(shape, 10, 8, HoReference::centre, 17))), 0.1) << shape_name(shape);
    }
  }
}

// triangle_up turned by 180 degrees is triangle_down (the same bumps as a set), whichever h_o reference;
// the bar turned by 180 degrees is itself.
TEST(ObstacleShapes, RotationTurnsTheLayout) {
  for (const HoReference ref : {HoReference::lowest_point, HoReference::centre}) {
    const auto up = bumps_of(make_obstacle(spec(ObstacleShape::triangle_up, 10, 5, ref, 180), 1.2));
    const auto down = bumps_of(make_obstacle(spec(ObstacleShape::triangle_down, 10, 5, ref), 1.2));
    ASSERT_EQ(up.size(), down.size());
    const auto same = [](const Vec3& q) { return q; };
    EXPECT_LT(set_miss(up, down, same), 1e-9);
    EXPECT_LT(set_miss(down, up, same), 1e-9);
    const auto bar = bumps_of(make_obstacle(spec(ObstacleShape::bar, 10, 5, ref), 1.2));
    const auto bar180 = bumps_of(make_obstacle(spec(ObstacleShape::bar, 10, 5, ref, 180), 1.2));
    EXPECT_LT(set_miss(bar, bar180, same), 1e-9);
  }
}

// The fill keeps clear of the bumps: a disc that touches_obstacle() calls clear overlaps no bump, and the
// fill's lattice (sites 1.02 d_max apart) around a triangle and a bar has no site within half a site
// spacing plus b/2 of a bump centre; a disc resting on the apex is clear, one reaching into it is not.
TEST(ObstacleShapes, TouchesObstacleKeepsDiscsOffTheBumps) {
  for (const ObstacleShape shape : all_shapes) {
    const ObstacleSpec ob = spec(shape, 6, 3, HoReference::lowest_point, 17);
    const auto p = layer_of(ob);
    const double r = 0.55;
    long clear = 0;
    for (double x = -5; x <= 5; x += 0.05)
      for (double y = 0; y <= 12; y += 0.05) {
        if (touches_obstacle(ob, x, y, r)) continue;
        ++clear;
        for (const auto& q : p) ASSERT_GE(std::hypot(q.x() - x, q.y() - y), r + b / 2 - 1e-12) << shape_name(shape);
      }
    EXPECT_GT(clear, 10000) << shape_name(shape);
    EXPECT_TRUE(touches_obstacle(ob, 0, ob.centre_y(), r));  // inside the outline, away from every bump
  }
  const ObstacleSpec tri = spec(ObstacleShape::triangle_up, 6, 3);
  double top = -INFINITY;
  for (const auto& q : layer_of(tri)) top = std::max(top, q.y());
  EXPECT_FALSE(touches_obstacle(tri, 0, top + b / 2 + 0.5 + 1e-9, 0.5));
  EXPECT_TRUE(touches_obstacle(tri, 0, top + b / 2 + 0.5 - 1e-9, 0.5));
  for (const std::string shape : {"triangle_up", "bar"}) {
    const Scene sc = scene_from(with(base_scene_text(), "count", "100") + "obstacle:\n  shape: " + shape +
                                "\n  diameter: 6\n" + (shape == "bar" ? "  height: 1.2\n" : "") +
                                "  h_o: 2\n  h_o_reference: lowest_point\n  bump_diameter: 0.3\n  mu: 0.4\n");
    double lattice_top = 0;
    const auto sites = lattice_sites(sc, 0.0, 100, lattice_top);
    const auto bumps = layer_of(*sc.obstacle);
    const double s = 1.02 * 1.1;
    double nearest = INFINITY;
    for (const auto& [x, y] : sites)
      for (const auto& q : bumps) nearest = std::min(nearest, std::hypot(q.x() - x, q.y() - y));
    std::printf("[measured] fill lattice around a %s: nearest site %.4f from a bump centre (>= %.4f)\n", shape.c_str(),
                nearest, 0.5 * s + b / 2);
    ASSERT_EQ(sites.size(), 100u);
    EXPECT_GE(nearest, 0.5 * s + b / 2 - 1e-12);
  }
}

// --- the scene -------------------------------------------------------------------------------------

namespace {
std::string shape_block(const std::string& shape, double d_o, double h_o, const std::string& extra = "",
                        const std::string& reference = "lowest_point") {
  return "obstacle:\n  shape: " + shape + "\n  diameter: " + std::to_string(d_o) + "\n  h_o: " + std::to_string(h_o) +
         "\n  h_o_reference: " + reference + "\n  bump_diameter: 0.3\n  mu: 0.4\n" + extra;
}
// The InputError of parsing the base scene (W = 10, thickness 1.2, top_y = 30) with this obstacle.
std::string error_of(const std::string& obstacle) {
  try {
    Scene::from_yaml(base_scene_text() + obstacle, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
#define EXPECT_REFUSED(obstacle, text)                                                              \
  do {                                                                                              \
    const std::string m_ = error_of(obstacle);                                                      \
    EXPECT_EQ(m_.rfind("bad.yaml: ", 0), 0u) << m_;                                                 \
    EXPECT_NE(m_.find(text), std::string::npos) << "expected '" << text << "', got '" << m_ << "'"; \
  } while (0)
}  // namespace

TEST(ObstacleShapes, SceneParsesEachShape) {
  EXPECT_EQ(error_of(shape_block("circle", 6, 2)), "");
  EXPECT_EQ(error_of(shape_block("triangle_up", 6, 2, "  rotation: 30\n")), "");
  EXPECT_EQ(error_of(shape_block("triangle_down", 6, 2)), "");
  EXPECT_EQ(error_of(shape_block("bar", 6, 2, "  height: 1.2\n")), "");
  const Scene s = scene_from(base_scene_text() + shape_block("bar", 6, 2, "  height: 1.2\n  rotation: -15\n"));
  EXPECT_EQ(s.obstacle->shape, ObstacleShape::bar);
  EXPECT_EQ(s.obstacle->height, 1.2);
  EXPECT_EQ(s.obstacle->rotation, -15.0);
  // format 1: no shape key is the paper's circle, its centre where it always was
  const Scene legacy = scene_from(base_scene_text() + obstacle_block(6, 2));
  EXPECT_EQ(legacy.obstacle->shape, ObstacleShape::circle);
  EXPECT_EQ(legacy.obstacle->rotation, 0.0);
  EXPECT_EQ(legacy.obstacle->centre_y(), 2 + 0.5 * 6);
}

TEST(ObstacleShapes, SceneRefusesByTheKey) {
  EXPECT_REFUSED(shape_block("square", 6, 2), "obstacle.shape: expected one of bar | circle | triangle_down | triangle_up");
  EXPECT_REFUSED(shape_block("bar", 6, 2), "obstacle.height: missing key");
  EXPECT_REFUSED(shape_block("circle", 6, 2, "  height: 1\n"), "obstacle.height: only a bar has a height");
  EXPECT_REFUSED(shape_block("triangle_up", 6, 2, "  height: 1\n"), "obstacle.height: only a bar has a height");
  EXPECT_REFUSED(shape_block("bar", 6, 2, "  height: 0.59\n"), "obstacle.height: a bar must be at least two bump diameters high");
  EXPECT_EQ(error_of(shape_block("bar", 6, 2, "  height: 0.6\n")), "");
  EXPECT_REFUSED(shape_block("bar", 0.5, 2, "  height: 1\n"), "obstacle.diameter: a bar must be at least two bump diameters long");
  EXPECT_REFUSED(shape_block("triangle_up", 0.8, 2), "obstacle.bump_diameter: too large for a triangle");
  EXPECT_REFUSED(shape_block("bar", 6, 2, "  height: -1\n"), "obstacle.height: expected a positive number");
  EXPECT_REFUSED(shape_block("bar", 6, 2, "  height: 1\n  rotation: left\n"), "obstacle.rotation: expected a number");
  // The side walls (x = +-5) by the bumps' envelope, not the outline's corners: a triangle of side 10.2
  // has its corners at x = +-5.1 but its rounded envelope ends at 5.1 - sqrt(3) b / 2 + b / 2 = 4.99.
  EXPECT_EQ(error_of(shape_block("triangle_up", 10.2, 2)), "");
  EXPECT_REFUSED(shape_block("triangle_up", 10.5, 2), "obstacle.diameter: the obstacle cuts the side walls");
  // turned by 30 degrees, a triangle of side 9 reaches x = 2 (9 / (2 sqrt 3) - b / 2) + b / 2 = 5.05
  EXPECT_EQ(error_of(shape_block("triangle_up", 9, 2)), "");
  EXPECT_REFUSED(shape_block("triangle_up", 9, 2, "  rotation: 30\n"),
                 "obstacle.diameter: the obstacle cuts the side walls (at obstacle.rotation = 30)");
  // a bar 9.9 x 2 fits lying (envelope to x = 4.95), not turned by 10 degrees (4.8 cos 10 + 0.85 sin 10 + b / 2
  // = 5.02)
  EXPECT_EQ(error_of(shape_block("bar", 9.9, 2, "  height: 2\n")), "");
  EXPECT_REFUSED(shape_block("bar", 9.9, 2, "  height: 2\n  rotation: 10\n"), "cuts the side walls");
  // The base, with h_o at the centre: a triangle pointing up reaches 2.60 below its centroid, one pointing
  // down 5.05 (its apex)
  EXPECT_EQ(error_of(shape_block("triangle_up", 9, 3, "", "centre")), "");
  EXPECT_REFUSED(shape_block("triangle_down", 9, 3, "", "centre"), "obstacle.h_o: the obstacle cuts the base");
  EXPECT_REFUSED(shape_block("bar", 6, 0.4, "  height: 1\n", "centre"), "obstacle.h_o: the obstacle cuts the base");
  // top_y = 30: a bar 2 high from h_o = 28.5 reaches 30.5; a triangle of side 9, 3 (9 / (2 sqrt 3) - b / 2) + b
  // = 7.64 high, from 23 reaches 30.64
  EXPECT_REFUSED(shape_block("bar", 6, 28.5, "  height: 2\n"), "obstacle.h_o: the obstacle reaches above recirculation.top_y");
  EXPECT_EQ(error_of(shape_block("bar", 6, 27.9, "  height: 2\n")), "");
  EXPECT_REFUSED(shape_block("triangle_up", 9, 23), "obstacle.h_o: the obstacle reaches above recirculation.top_y");
  EXPECT_REFUSED("obstacle:\n  shape: bar\n  diameter: 6\n  height: 4\n  h_o: 2\n  h_o_reference: lowest_point\n"
                 "  bump_diameter: 1.5\n  mu: 0.4\n",
                 "obstacle.bump_diameter: thicker than the silo");
  // the circle's messages as before
  EXPECT_REFUSED(obstacle_block(12, 3), "obstacle.diameter: the obstacle cuts the side walls");
  EXPECT_REFUSED(shape_block("circle", 0.5, 3), "obstacle.bump_diameter: larger than the obstacle's radius");
}

// Continuing a state with another obstacle shape, size or rotation is a physical difference.
TEST(ObstacleShapes, ShapeIsAPhysicalDifference) {
  const Scene tri = scene_from(base_scene_text() + shape_block("triangle_up", 6, 2));
  const Scene down = scene_from(base_scene_text() + shape_block("triangle_down", 6, 2));
  const Scene turned = scene_from(base_scene_text() + shape_block("triangle_up", 6, 2, "  rotation: 5\n"));
  EXPECT_NE(tri.physics_difference(down, true).find("obstacle.shape is triangle_down in the state's scene"), std::string::npos);
  EXPECT_NE(tri.physics_difference(turned, true).find("obstacle.rotation"), std::string::npos);
  EXPECT_EQ(tri.physics_difference(tri, true), "");
}

// --- a grain bouncing off a vertex bump ---------------------------------------------------------------

namespace {

constexpr double kn = 1e6, gn = 200;
double mass_of(double d) { return M_PI / 6 * d * d * d; }  // rho = 1
double tc_of(double m_e) { return M_PI / std::sqrt(kn / m_e - 0.25 * gn * gn); }
double en_of(double m_e) { return std::exp(-0.5 * gn * tc_of(m_e)); }

// A grain of d = 1 sent at speed 1 straight down onto the highest bump of the middle layer whose x is
// largest (`corner`) or nearest 0 (the apex), its centre exactly above that bump's: a head-on impact on one
// fixed bump, m_e = m. No gravity (the speed of a drop from 0.5 d), dt = 1e-6 (t_c = 2.3e-3 in 2300 steps,
// as the head-on wall tests). The silo is 1.5 thick so that a layer (z = 0.75) lies on its mid-plane.
void vertex_bounce(const std::string& obstacle, bool corner, const std::string& obstacle_mu) {
  const Scene sc = scene_from(with(with(with(base_scene_text(), "gravity", "0"), "dt", "1.0e-6"), "thickness", "1.5") +
                              obstacle + "  mu: " + obstacle_mu + "\n");
  Simulation sim(sc);
  const auto& f = sim.obstacle_grains();
  Vec3 target(0, -INFINITY, 0);
  for (size_t i = 0; i < f.size(); ++i) {
    const Vec3 q = f.pos.get(i);
    if (std::abs(q.z() - 0.75) > 1e-12) continue;
    const bool better = corner ? (q.x() > target.x() + 1e-9 || (q.x() > target.x() - 1e-9 && q.y() > target.y()))
                               : q.y() > target.y();
    if (better) target = q;
  }
  if (!corner) {
    ASSERT_NEAR(target.x(), 0.0, 1e-12) << "the apex on the axis";
  }
  const double d = 1, gap = 5e-4;
  sim.set_grains(grains({{target + Vec3(0, 0.5 * d + f.radius + gap, 0), {0, -1, 0}, Vec3::Zero(), d}}));
  long steps = 0, in_contact = 0, most_contacts = 0;
  bool started = false;
  for (; steps < 100000; ++steps) {
    sim.step(1);
    if (sim.contact_count() > 0) {
      started = true, ++in_contact;
      most_contacts = std::max(most_contacts, sim.contact_count());
    } else if (started) {
      break;
    }
  }
  ASSERT_TRUE(started && steps < 100000) << "no complete contact";
  const auto g = sim.grains_by_id();
  const double m = mass_of(d), tc = tc_of(m), e = en_of(m), e_meas = g.velocity[0].y() / 1.0, tc_meas = in_contact * 1e-6;
  std::printf("[measured] %s (mu %s): e_n %.6f (analytic %.6f, %+.3f%%), t_c %.6e (analytic %.6e, %+.3f%%)\n",
              corner ? "bar corner" : "triangle apex", obstacle_mu.c_str(), e_meas, e, 100 * (e_meas / e - 1), tc_meas, tc,
              100 * (tc_meas / tc - 1));
  EXPECT_EQ(most_contacts, 1) << "one bump only";
  EXPECT_NEAR(e_meas, e, 0.01 * e);
  EXPECT_NEAR(tc_meas, tc, 0.01 * tc);
  EXPECT_LT(std::abs(g.velocity[0].x()) + std::abs(g.velocity[0].z()), 1e-12) << "head-on: no sideways kick";
  ASSERT_GT(std::abs(en_of(0.5 * m) - e), 0.03 * e);  // tells m_e = m from a pair's m / 2
}

}  // namespace

TEST(ObstacleShapes, GrainBouncesOffTheTriangleApexLikeOffABump) {
  const std::string tri = "obstacle:\n  shape: triangle_up\n  diameter: 6\n  h_o: 3\n  h_o_reference: lowest_point\n"
                          "  bump_diameter: 0.3\n";
  vertex_bounce(tri, false, "0.0");
  vertex_bounce(tri, false, "0.4");
}

TEST(ObstacleShapes, GrainBouncesOffTheBarCornerLikeOffABump) {
  const std::string bar = "obstacle:\n  shape: bar\n  diameter: 6\n  height: 1.2\n  h_o: 3\n  h_o_reference: lowest_point\n"
                          "  bump_diameter: 0.3\n";
  vertex_bounce(bar, true, "0.0");
  vertex_bounce(bar, true, "0.4");
}
