// The paper's Figure 2 as numbers: every house scaled to the unit square and mirrored so
// that its kitchen lies in the bottom-left quadrant, then per room type the share of
// houses whose room of that type covers each cell. Row 0 is the top of the figure, column
// 0 its left; "bottom-left" is the last rows' first columns.
#pragma once

#include <array>
#include <vector>

#include "sim/house_plan.h"

namespace unscene {

struct RoomPriors {
  int cells = 48;
  int houses = 0;  // houses with a kitchen, the ones counted
  std::array<std::vector<float>, kNumTargetTypes> density;  // per type, cells x cells, [0, 1]

  // The density-weighted centre of a type, (column, row) in cells.
  Eigen::Vector2d centroid(RoomType type) const;
  // The cell of a type's highest density, (column, row).
  Eigen::Vector2i peak(RoomType type) const;
};

RoomPriors room_priors(const std::vector<HousePlan>& plans, int cells = 48);

}  // namespace unscene
