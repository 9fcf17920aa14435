#include "render/camera.h"

#include <cmath>

#include "sim/error.h"

namespace unscene {

void check_camera(const CameraSettings& c) {
  if (c.width < 1 || c.height < 1 || c.width > 4096 || c.height > 4096)
    throw Error("camera resolution " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                " is out of range (1 to 4096)");
  if (!(c.hfov_deg > 0 && c.hfov_deg < 180))
    throw Error("camera field of view must lie in (0, 180) degrees");
  if (!(c.max_depth > 0)) throw Error("camera max depth must be positive");
  if (c.threads < 1) throw Error("renderer threads must be at least 1");
}

CameraFrame camera_frame(const CameraSettings& c, const Pose& pose) {
  CameraFrame f;
  f.eye = pose.position + Vec3(0, c.sensor_height, 0);
  f.forward = pose.forward();
  f.up = Vec3(0, 1, 0);
  f.right = Vec3(std::cos(pose.yaw), 0, -std::sin(pose.yaw));
  f.tan_half_h = std::tan(c.hfov_deg * M_PI / 360.0);
  f.tan_half_v = f.tan_half_h * c.height / c.width;
  return f;
}

}  // namespace unscene
