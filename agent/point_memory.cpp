#include "agent/point_memory.h"

#include <algorithm>
#include <cmath>

#include "sim/episode_frame.h"
#include "sim/error.h"

namespace unscene {

PointMemory::PointMemory(double keep, double cell, double half_extent)
    : keep_(keep),
      cell_(cell),
      half_extent_(half_extent),
      side_(static_cast<int>(std::ceil(2 * half_extent / cell))) {
  require(keep >= 0 && keep < 1, "the point memory keeps a share in [0, 1)");
  require(cell > 0 && half_extent > cell, "the point memory needs a grid");
  mass_.assign(static_cast<size_t>(side_) * side_, 0.0f);
}

void PointMemory::reset() { std::fill(mass_.begin(), mass_.end(), 0.0f); }

Eigen::Vector2d PointMemory::centre(int row, int col) const {
  return {-half_extent_ + (row + 0.5) * cell_, -half_extent_ + (col + 0.5) * cell_};
}

Eigen::Vector2d PointMemory::add(const std::vector<float>& heatmap, int crop_cells, double crop_m,
                                 const Eigen::Vector2d& gps, double compass) {
  require(heatmap.size() == static_cast<size_t>(crop_cells) * crop_cells,
          "the point memory needs a square heatmap");
  for (float& m : mass_) m *= static_cast<float>(keep_);
  // Each crop cell's mass goes to the four grid cells around its centre, bilinearly: the
  // mass is kept whatever the heading, where sampling the crop at the grid's cells would
  // miss some of its cells and count others twice.
  const double crop_cell = crop_m / crop_cells, middle = crop_cells / 2.0 - 0.5;
  for (int row = 0; row < crop_cells; ++row)
    for (int col = 0; col < crop_cells; ++col) {
      const float mass = heatmap[static_cast<size_t>(row) * crop_cells + col];
      if (mass <= 0) continue;
      const Eigen::Vector2d ahead_right((middle - row) * crop_cell, (col - middle) * crop_cell);
      const Eigen::Vector2d at =
          (from_agent_frame(gps, compass, ahead_right).array() + half_extent_) / cell_ - 0.5;
      const int r = static_cast<int>(std::floor(at.x())), c = static_cast<int>(std::floor(at.y()));
      const double fr = at.x() - r, fc = at.y() - c;
      for (int dr = 0; dr <= 1; ++dr)
        for (int dc = 0; dc <= 1; ++dc) {
          if (r + dr < 0 || r + dr >= side_ || c + dc < 0 || c + dc >= side_) continue;
          const double w = (dr ? fr : 1 - fr) * (dc ? fc : 1 - fc);
          mass_[index(r + dr, c + dc)] += static_cast<float>(w * mass);
        }
    }
  return most_likely();
}

Eigen::Vector2d PointMemory::most_likely() const {
  // A crop cell's mass is spread over a 2 x 2 window of grid cells: the window of most mass
  // is the most likely place, its mass-weighted centre the point.
  float best = -1;
  int best_r = 0, best_c = 0;
  for (int r = 0; r + 1 < side_; ++r)
    for (int c = 0; c + 1 < side_; ++c) {
      const float sum = mass_[index(r, c)] + mass_[index(r, c + 1)] + mass_[index(r + 1, c)] +
                        mass_[index(r + 1, c + 1)];
      if (sum > best) best = sum, best_r = r, best_c = c;
    }
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  double total = 0;
  for (int dr = 0; dr <= 1; ++dr)
    for (int dc = 0; dc <= 1; ++dc) {
      const double m = mass_[index(best_r + dr, best_c + dc)];
      point += m * centre(best_r + dr, best_c + dc), total += m;
    }
  return total > 0
             ? Eigen::Vector2d(point / total)
             : Eigen::Vector2d(0.5 * (centre(best_r, best_c) + centre(best_r + 1, best_c + 1)));
}

void PointMemory::forget(const Eigen::Vector2d& place, double radius) {
  for (int r = 0; r < side_; ++r)
    for (int c = 0; c < side_; ++c)
      if ((centre(r, c) - place).norm() <= radius) mass_[index(r, c)] = 0;
}

}  // namespace unscene
