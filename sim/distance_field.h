// Geodesic distance fields on a fine top-down grid. The navigable grid rasterises the
// navmesh once per house; a distance field is a Dijkstra search over it with 32 move
// directions (steps up to (3, 2) cells, each checked cell by cell), whose largest angular
// gap of 18.4 degrees bounds the overestimate in open space by 1.3%. One field from an
// episode's start answers the distance to every candidate goal at once; a field from a
// target region answers the distance to that region from anywhere.
#pragma once

#include <limits>
#include <vector>

#include "sim/map_grid.h"
#include "sim/navmesh.h"

namespace unscene {

class NavigableGrid {
 public:
  // Cells whose centre lies on the navmesh, at `metres_per_cell` (default 0.1 m).
  static NavigableGrid from_navmesh(const NavMesh& navmesh, double metres_per_cell = 0.1);

  const MapGrid& grid() const { return grid_; }
  bool navigable(int index) const { return navigable_[index] != 0; }
  bool navigable(const Cell& cell) const {
    return grid_.in_bounds(cell) && navigable_[grid_.index(cell)];
  }
  // The navigable cell containing p, or the nearest one within `search` cells; -1 if none.
  int nearest_navigable(const Vec3& p, int search = 3) const;
  float height() const { return height_; }

 private:
  MapGrid grid_;
  std::vector<uint8_t> navigable_;
  float height_ = 0;  // navmesh height, for turning cells back into points
};

class DistanceField {
 public:
  // Distances from the point p (which should be navigable).
  static DistanceField from_point(const NavigableGrid& grid, const Vec3& p);
  // Distances from the nearest of several source cells (each at distance 0).
  static DistanceField from_cells(const NavigableGrid& grid, const std::vector<int>& sources);

  // The distance at p's cell (or the nearest navigable one); infinity where unreachable.
  double at(const Vec3& p) const;
  double at_index(int index) const { return distance_[index]; }
  const NavigableGrid& grid() const { return *grid_; }

 private:
  DistanceField(const NavigableGrid& grid, std::vector<float> distance)
      : grid_(&grid), distance_(std::move(distance)) {}
  static std::vector<float> search(const NavigableGrid& grid,
                                   std::vector<std::pair<int, float>> sources);

  const NavigableGrid* grid_;
  std::vector<float> distance_;
};

}  // namespace unscene
