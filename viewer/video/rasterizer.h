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
  // The same into `out`, reusing its buffer when it holds one (a video writer's spent frame):
  // a fresh 3.4 MB buffer a frame costs its page faults.
  void draw(const FrameDescription& frame, Image& out);

 private:
  struct Fonts;
  std::unique_ptr<Fonts> fonts_;
};

}  // namespace unscene
