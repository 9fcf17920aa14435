// The Cairo side of `unscene figure`: one drawing function written out as PDF and SVG
// (vector) and PNG, and the pieces the figures share: colour maps, text, rasters painted
// cell-sharp, markers, a top-down map placed in a panel, and a back-end that draws the
// composer's FrameDescription as vector graphics (the rasteriser's twin, so a figure of a
// frame is the frame of the video). Sizes are in points (1/72 in).
#pragma once

#include <cairo.h>

#include <filesystem>
#include <functional>
#include <string>

#include "render/map_image.h"
#include "sim/map_grid.h"
#include "sim/topdown.h"
#include "viewer/video/frame.h"

namespace unscene::figure {

constexpr double kPageWidth = 7.0 * 72;    // a two-column paper's text width
constexpr double kColumnWidth = 3.3 * 72;  // one of its columns
constexpr double kPrintDpi = 300;

struct Rgb {
  double r = 0, g = 0, b = 0;  // [0, 1]
};
Rgb rgb(Color c);
Rgb viridis(double t);  // t in [0, 1]
void set_source(cairo_t* cr, const Rgb& c, double alpha = 1);

enum class Align { left, centre, right };
// Text in DejaVu Sans with its baseline at y.
void text(cairo_t* cr, double x, double y, const std::string& s, double size,
          Align align = Align::left, bool bold = false);
double text_width(cairo_t* cr, const std::string& s, double size, bool bold = false);

// Paints `image` into the rectangle: cells kept sharp (nearest) or smoothed (bilinear).
void paint_image(cairo_t* cr, const Image& image, double x, double y, double width, double height,
                 bool smooth = false);

// Markers, centred on (x, y); `heading` in radians of the page (0 = right, pi/2 = down).
void agent_arrow(cairo_t* cr, double x, double y, double heading, double size, const Rgb& fill,
                 const Rgb& outline = {1, 1, 1});
void star(cairo_t* cr, double x, double y, double radius, const Rgb& fill);
void dot(cairo_t* cr, double x, double y, double radius, const Rgb& fill, bool hollow = false);

// A map grid placed in a panel, north (-z) up, uniformly scaled and centred.
struct MapPanel {
  MapGrid grid;
  double x = 0, y = 0;  // the page position of the grid's corner (origin_x, origin_z)
  double scale = 1;     // points per cell
  double to_x(double world_x) const {
    return x + (world_x - grid.origin_x) / grid.metres_per_cell * scale;
  }
  double to_y(double world_z) const {
    return y + (world_z - grid.origin_z) / grid.metres_per_cell * scale;
  }
  double points_per_metre() const { return scale / grid.metres_per_cell; }
  // Paints an image of another grid (one pixel a cell) where that grid lies.
  void paint(cairo_t* cr, const Image& image, const MapGrid& image_grid, bool smooth = false) const;

  static MapPanel fit(const MapGrid& grid, double x, double y, double width, double height);
};

// The house from above, one pixel a map cell: white outside, rooms light grey and their
// obstacles darker, rooms for which `tint` is true in their type's colour (lightened).
Image plan_image(const TopDownMaps& maps, const std::function<bool(RoomType)>& tint);

// The composer's frame description drawn with Cairo, one frame pixel to one unit.
void draw_frame(cairo_t* cr, const FrameDescription& frame);

// Draws one figure of `width` x `height` points into BASE.pdf, BASE.svg and BASE.png (at
// `png_dpi`), each written to a temporary name and renamed; reruns give the same bytes.
void write_figure(const std::filesystem::path& base, double width, double height, double png_dpi,
                  const std::function<void(cairo_t*)>& draw);

}  // namespace unscene::figure
