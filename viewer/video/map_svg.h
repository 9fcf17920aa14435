// One panel of a frame description as SVG (the web viewer's map export, frames/N/map.svg):
// the same description the rasteriser draws, in vector shapes, so a figure can be edited and
// scaled. A map given as regions of cells (MapCells: each room, then the cells of a room drawn
// in another colour) becomes one path per region, the region's cell boundary traced into closed
// polygons (holes included); other raster layers become rectangles of one colour each, cells of
// equal colour merged into runs along rows and then into rectangles down columns; lines,
// markers, rectangles and labels become SVG elements classed by their names ("path", "plan",
// "agent", "start").
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "viewer/video/frame.h"

namespace unscene {

// Cells of a grid drawn in one colour.
struct CellRegion {
  std::string name;  // its SVG classes ("room bedroom", "obstacle")
  int room = -1;     // the room it belongs to (data-room), or -1
  Color color;
  std::vector<int> cells;  // row-major indices into the grid
};

// A raster layer of the frame as regions of its cells, drawn in order in its place.
struct MapCells {
  std::string layer;  // the image layer it replaces ("map")
  int rows = 0, cols = 0;
  std::vector<CellRegion> regions;
};

// What lies in `panel`: image layers inside it (`map`'s layer as its regions' polygons),
// rectangles inside it, lines and markers clipped to it, labels that start in it; coordinates
// relative to the panel's top-left corner.
std::string panel_svg(const FrameDescription& frame, const Box& panel, const std::string& title,
                      const MapCells* map = nullptr);

// The closed boundaries of a set of cells of a rows x cols grid, in cell-corner coordinates
// (x a column, y a row): outer boundaries clockwise on screen (y down), holes anticlockwise,
// so that the signed areas sum to the number of cells. Cells that touch only at a corner are
// separate polygons. Collinear corners are left out.
std::vector<std::vector<Eigen::Vector2i>> cell_boundaries(const std::vector<int>& cells, int rows,
                                                          int cols);

}  // namespace unscene
