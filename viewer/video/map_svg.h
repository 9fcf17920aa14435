// One panel of a frame description as SVG (the web viewer's map export, frames/N/map.svg):
// the same description the rasteriser draws, in vector shapes, so a figure can be edited and
// scaled. Raster layers become rectangles of one colour each, cells of equal colour merged
// into runs along rows and then into rectangles down columns; lines, markers, rectangles and
// labels become SVG elements classed by their names ("path", "plan", "agent", "start").
#pragma once

#include <string>

#include "viewer/video/frame.h"

namespace unscene {

// What lies in `panel`: image layers inside it, rectangles inside it, lines and markers clipped
// to it, labels that start in it; coordinates relative to the panel's top-left corner.
std::string panel_svg(const FrameDescription& frame, const Box& panel, const std::string& title);

}  // namespace unscene
