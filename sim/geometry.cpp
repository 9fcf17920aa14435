#include "sim/geometry.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace unscene {
namespace {

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool strictly_inside_triangle(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  constexpr double kEps = 1e-12;
  return cross(b - a, p - a) > kEps && cross(c - b, p - b) > kEps && cross(a - c, p - c) > kEps;
}

}  // namespace

double signed_area(const Polygon& polygon) {
  double twice = 0;
  for (size_t i = 0; i < polygon.size(); ++i)
    twice += cross(polygon[i], polygon[(i + 1) % polygon.size()]);
  return 0.5 * twice;
}

Rect bounding_rect(const Polygon& polygon) {
  assert(!polygon.empty());
  Rect r{polygon[0], polygon[0]};
  for (const Vec2& p : polygon) {
    r.min = r.min.cwiseMin(p);
    r.max = r.max.cwiseMax(p);
  }
  return r;
}

bool contains(const Polygon& polygon, const Vec2& p) {
  bool inside = false;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double distance_to_boundary(const Polygon& polygon, const Vec2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < polygon.size(); ++i)
    best = std::min(best, distance_to_segment(p, polygon[i], polygon[(i + 1) % polygon.size()]));
  return best;
}

bool contains_with_margin(const Polygon& polygon, const Vec2& p, double margin) {
  return contains(polygon, p) && distance_to_boundary(polygon, p) >= margin;
}

std::vector<int> triangulate(const Polygon& polygon) {
  std::vector<int> remaining(polygon.size());
  for (size_t i = 0; i < polygon.size(); ++i) remaining[i] = static_cast<int>(i);
  std::vector<int> triangles;
  while (remaining.size() > 3) {
    const size_t n = remaining.size();
    bool clipped = false;
    for (size_t i = 0; i < n && !clipped; ++i) {
      const int ia = remaining[(i + n - 1) % n], ib = remaining[i], ic = remaining[(i + 1) % n];
      const Vec2 &a = polygon[ia], &b = polygon[ib], &c = polygon[ic];
      if (cross(b - a, c - b) <= 1e-12) continue;  // reflex or degenerate corner
      bool ear = true;
      for (int other : remaining) {
        if (other == ia || other == ib || other == ic) continue;
        if (strictly_inside_triangle(polygon[other], a, b, c)) {
          ear = false;
          break;
        }
      }
      if (!ear) continue;
      triangles.insert(triangles.end(), {ia, ib, ic});
      remaining.erase(remaining.begin() + static_cast<long>(i));
      clipped = true;
    }
    // A simple polygon always has an ear; none means collinear leftovers, which add no area.
    if (!clipped) break;
  }
  if (remaining.size() == 3) triangles.insert(triangles.end(), remaining.begin(), remaining.end());
  return triangles;
}

Polygon remove_collinear(const Polygon& polygon) {
  Polygon out;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& prev = polygon[(i + n - 1) % n];
    const Vec2& next = polygon[(i + 1) % n];
    if (std::abs(cross(polygon[i] - prev, next - polygon[i])) > 1e-9) out.push_back(polygon[i]);
  }
  return out;
}

}  // namespace unscene
