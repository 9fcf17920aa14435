// Turns frame descriptions into pixels with OpenCV; text through OpenCV's freetype module
// with DejaVu Sans. One rasteriser per thread (the font face is not shared).
#pragma once

#include <memory>

#include "viewer/video/frame.h"

namespace unscene {

class Rasterizer {
 public:
  // Throws Error when the DejaVu fonts cannot be loaded.
  Rasterizer();
  ~Rasterizer();
  Image draw(const FrameDescription& frame);

 private:
  struct Fonts;
  std::unique_ptr<Fonts> fonts_;
};

}  // namespace unscene
