// A memory of where the target is, beyond the paper: the point predictor's heatmaps over the
// egocentric crop, accumulated in a grid fixed to the episode frame. Predicted again every few
// steps from maps that change a little, the most likely cell of a single heatmap jumps between
// places of similar mass (two bedrooms, two ends of one room); each jump is a new goal, and
// the agent walks back and forth between them. The memory adds each new heatmap to what it
// kept of the earlier ones, so the point moves only when the new evidence outweighs the old.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace unscene {

class PointMemory {
 public:
  // `keep`: the share of its mass the memory keeps at each new heatmap, in [0, 1).
  // `cell`: the grid's cell size, metres; `half_extent`: the grid reaches this far from the
  // episode's start in each direction (heatmap cells beyond it are dropped).
  PointMemory(double keep, double cell, double half_extent);

  void reset();
  // Adds a heatmap of crop_cells x crop_cells probabilities laid out as the ego crops (row 0
  // farthest ahead, column 0 farthest left; sim/topdown.h), `crop_m` metres on a side, seen
  // from `gps` and `compass`; returns the centre of the memory's most likely cell, episode
  // frame: the mass-weighted centre of the 2 x 2 cells of most mass.
  Eigen::Vector2d add(const std::vector<float>& heatmap, int crop_cells, double crop_m,
                      const Eigen::Vector2d& gps, double compass);
  // Clears the cells within `radius` of `place` (a stop refused there: not the target).
  void forget(const Eigen::Vector2d& place, double radius);

 private:
  int index(int row, int col) const { return row * side_ + col; }
  Eigen::Vector2d centre(int row, int col) const;
  Eigen::Vector2d most_likely() const;

  double keep_, cell_, half_extent_;
  int side_;
  std::vector<float> mass_;  // [row][col]; row along the episode frame's x, col along its y
};

}  // namespace unscene
