// A frame description: what to draw, in canvas pixels, without drawing it. The composer
// builds one from a record and a step; the rasteriser (viewer/video/rasterizer.h) turns it into
// pixels. Layers are drawn in the order of the members: images, rectangles, lines, markers,
// labels.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/map_image.h"

namespace unscene {

struct Color {
  uint8_t r = 0, g = 0, b = 0;
};

struct Box {
  int x = 0, y = 0, width = 0, height = 0;
};

// A raster (a rendered view, a map, a mask) scaled into `area`.
struct ImageLayer {
  std::string name;
  Image image;
  Box area;
  bool smooth = false;  // bilinear, else nearest (maps keep their cells sharp)
};

struct RectangleShape {
  Box box;
  Color color;
  int line_width = 0;  // 0 fills
  float alpha = 1;
};

struct Polyline {
  std::vector<Eigen::Vector2d> points;
  std::vector<Color> colors;  // one per segment, or a single colour for all
  double width = 2;
  Box clip;          // drawn only inside this box (the panel it belongs to)
  std::string name;  // what it shows ("path", "plan"), for tests and the SVG export
};

enum class MarkerShape { circle, square, arrow, cross };

struct Marker {
  std::string name;
  Eigen::Vector2d at;
  MarkerShape shape = MarkerShape::circle;
  Color color;
  double size = 6;     // radius-like, pixels
  double heading = 0;  // arrows: direction in image coordinates (radians, 0 = +x, +pi/2 = down)
  Box clip;            // drawn only when its centre is inside this box
};

struct Label {
  Eigen::Vector2d at;  // top-left of the text
  std::string text;
  double height = 14;  // pixels
  Color color;
  bool bold = false;
};

struct FrameDescription {
  int width = 0;
  int height = 0;
  Color background{255, 255, 255};
  std::vector<ImageLayer> images;
  std::vector<RectangleShape> rectangles;
  std::vector<Polyline> lines;
  std::vector<Marker> markers;
  std::vector<Label> labels;

  const Marker* marker(const std::string& name) const {
    for (const Marker& m : markers)
      if (m.name == name) return &m;
    return nullptr;
  }
};

}  // namespace unscene
