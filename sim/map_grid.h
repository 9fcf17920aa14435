// The top-down grid used by every map in the project. Rows run along +z, columns along +x;
// cell (row, col) covers [origin + col * m, origin + (col + 1) * m) in x and likewise in z.
// This header is the only place the world <-> cell conversion is written.
#pragma once

#include <cmath>

#include "sim/geometry.h"

namespace unscene {

struct Cell {
  int row = 0;
  int col = 0;
  bool operator==(const Cell& other) const { return row == other.row && col == other.col; }
};

struct MapGrid {
  double origin_x = 0;
  double origin_z = 0;
  double metres_per_cell = 0.05;
  int rows = 0;
  int cols = 0;

  // A grid covering `rect` with `margin` metres around it.
  static MapGrid covering(const Rect& rect, double metres_per_cell, double margin = 0) {
    MapGrid grid;
    grid.metres_per_cell = metres_per_cell;
    grid.origin_x = rect.min.x() - margin;
    grid.origin_z = rect.min.y() - margin;
    grid.cols = static_cast<int>(std::ceil((rect.width() + 2 * margin) / metres_per_cell));
    grid.rows = static_cast<int>(std::ceil((rect.depth() + 2 * margin) / metres_per_cell));
    return grid;
  }

  Cell world_to_cell(double x, double z) const {
    return {static_cast<int>(std::floor((z - origin_z) / metres_per_cell)),
            static_cast<int>(std::floor((x - origin_x) / metres_per_cell))};
  }
  Cell world_to_cell(const Vec2& xz) const { return world_to_cell(xz.x(), xz.y()); }

  // The (x, z) centre of a cell.
  Vec2 cell_to_world(const Cell& cell) const {
    return {origin_x + (cell.col + 0.5) * metres_per_cell,
            origin_z + (cell.row + 0.5) * metres_per_cell};
  }

  bool in_bounds(const Cell& cell) const {
    return cell.row >= 0 && cell.row < rows && cell.col >= 0 && cell.col < cols;
  }
  int index(const Cell& cell) const { return cell.row * cols + cell.col; }
  int size() const { return rows * cols; }
};

}  // namespace unscene
