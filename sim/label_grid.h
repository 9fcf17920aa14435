// A grid of labelled cells (rooms, or outside) and the polygons and walls it outlines: the
// house generator lays rooms out on one, and the floor-plan importer (sim/plan_import.h)
// segments real plans on one. Cell (row, col) covers origin + cell * [col, col + 1] x
// [row, row + 1] in (x, z).
#pragma once

#include <vector>

#include "sim/geometry.h"

namespace unscene {

constexpr int kOutsideCell = -1;

struct LabelGrid {
  int rows = 0;
  int cols = 0;
  std::vector<int> labels;

  bool in(int r, int c) const { return r >= 0 && r < rows && c >= 0 && c < cols; }
  int at(int r, int c) const { return in(r, c) ? labels[r * cols + c] : kOutsideCell; }
  int& ref(int r, int c) { return labels[r * cols + c]; }
};

// The outline of the cells labelled `label`, counter-clockwise, collinear corners removed;
// empty when they are not one piece without holes.
Polygon trace_outline(const LabelGrid& g, int label, const Vec2& origin, double cell);

// A maximal straight piece of boundary between two labels: room_a < room_b, or a room and
// the outside (room_b = kOutside, sim/house_plan.h).
struct BoundarySegment {
  Vec2 a, b;
  int room_a, room_b;
};
std::vector<BoundarySegment> boundary_segments(const LabelGrid& g, const Vec2& origin, double cell);

}  // namespace unscene
