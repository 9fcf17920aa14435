// Plane geometry on the floor. Plans live in the (x, z) plane of Habitat's world frame
// (metres, +Y up, -Z forward); a Vec2 is (x, z). Polygons are simple, listed
// counter-clockwise in (x, z) coordinates (positive signed area), without a repeated
// closing vertex.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace unscene {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Polygon = std::vector<Vec2>;

// Axis-aligned rectangle on the floor.
struct Rect {
  Vec2 min;
  Vec2 max;

  double width() const { return max.x() - min.x(); }
  double depth() const { return max.y() - min.y(); }
  double area() const { return width() * depth(); }
  Vec2 center() const { return 0.5 * (min + max); }
  bool contains(const Vec2& p) const {
    return p.x() >= min.x() && p.x() <= max.x() && p.y() >= min.y() && p.y() <= max.y();
  }
  // Interiors intersect (touching edges do not count).
  bool overlaps(const Rect& other) const {
    return min.x() < other.max.x() && other.min.x() < max.x() && min.y() < other.max.y() &&
           other.min.y() < max.y();
  }
  bool operator==(const Rect& other) const { return min == other.min && max == other.max; }
  bool operator!=(const Rect& other) const { return !(*this == other); }
  Rect inflated(double margin) const {
    return {min - Vec2(margin, margin), max + Vec2(margin, margin)};
  }
};

// Signed area; positive for counter-clockwise polygons.
double signed_area(const Polygon& polygon);

Rect bounding_rect(const Polygon& polygon);

// Even-odd test; points on the boundary may go either way.
bool contains(const Polygon& polygon, const Vec2& p);

// Distance from p to the nearest edge of the polygon.
double distance_to_boundary(const Polygon& polygon, const Vec2& p);

// Inside the polygon and at least `margin` metres from its boundary.
bool contains_with_margin(const Polygon& polygon, const Vec2& p, double margin);

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b);

// Triangulates a simple counter-clockwise polygon by ear clipping; returns vertex indices,
// three per triangle, each triangle counter-clockwise.
std::vector<int> triangulate(const Polygon& polygon);

// Removes vertices that lie on the straight line between their neighbours.
Polygon remove_collinear(const Polygon& polygon);

}  // namespace unscene
