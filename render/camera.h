// The pinhole camera shared by both renderers: Habitat's agent sensor (at 1.25 m above the
// agent's position, 90 degree horizontal field of view, 256 x 256 by default), looking
// along the agent's heading. Pixel (x, y) looks through its centre; row 0 is the top.
// Depth is z-depth (distance along the view axis, as Habitat's depth sensor), clipped to
// [0, max_depth] and divided by max_depth; a ray that hits nothing reads 1.
#pragma once

#include <string>

#include "sim/geometry.h"
#include "sim/motion.h"

namespace unscene {

struct CameraSettings {
  int width = 256;
  int height = 256;
  double hfov_deg = 90;
  double sensor_height = 1.25;
  double max_depth = 10;
  int threads = 1;  // worker threads a renderer may use
};

// Throws Error for a resolution of zero or above 4096, or a field of view out of (0, 180).
void check_camera(const CameraSettings& camera);

struct CameraFrame {
  Vec3 eye;
  Vec3 forward;  // unit, horizontal
  Vec3 right;    // unit
  Vec3 up;       // +Y
  double tan_half_h;
  double tan_half_v;
};

CameraFrame camera_frame(const CameraSettings& camera, const Pose& pose);

// The ray through pixel (x, y), scaled so that its forward component is 1: the ray
// parameter at a hit is the z-depth.
inline Vec3 pixel_ray(const CameraFrame& f, const CameraSettings& c, int x, int y) {
  const double sx = (2.0 * (x + 0.5) / c.width - 1.0) * f.tan_half_h;
  const double sy = (1.0 - 2.0 * (y + 0.5) / c.height) * f.tan_half_v;
  return f.forward + sx * f.right + sy * f.up;
}

// One rendered view: sRGB bytes (rows from the top, 3 per pixel) and normalised depth.
struct Frame {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;
  std::vector<float> depth;
  void resize(int w, int h) {
    width = w, height = h;
    rgb.resize(static_cast<size_t>(w) * h * 3);
    depth.resize(static_cast<size_t>(w) * h);
  }
};

}  // namespace unscene
