// The episode frame: the start pose's frame, in which Habitat's GPS sensor reports
// (forward, right) metres and its compass the heading (left turns positive). Learned and
// classical agents work in it (they are never told the world frame); records and pictures
// are in the world frame, so this is the one place the two are converted.
#pragma once

#include <cmath>

#include "sim/geometry.h"
#include "sim/motion.h"

namespace unscene {

class EpisodeFrame {
 public:
  explicit EpisodeFrame(const Pose& start) : start_(start) {}

  // (forward, right) of the start pose, metres.
  Eigen::Vector2d from_world(const Vec3& p) const {
    const Vec3 d = p - start_.position;
    const double c = std::cos(start_.yaw), s = std::sin(start_.yaw);
    const double x = c * d.x() - s * d.z();  // right
    const double z = s * d.x() + c * d.z();  // backwards
    return {-z, x};
  }
  // Back to the world, at the height of the start.
  Vec3 to_world(const Eigen::Vector2d& gps) const {
    const double x = gps.y(), z = -gps.x();
    const double c = std::cos(start_.yaw), s = std::sin(start_.yaw);
    return start_.position + Vec3(c * x + s * z, 0, -s * x + c * z);
  }
  double compass(double world_yaw) const { return wrap_angle(world_yaw - start_.yaw); }

 private:
  Pose start_;
};

// A point seen from an agent at `gps` with heading `compass`, in the agent's own frame:
// (ahead, right) metres.
inline Eigen::Vector2d to_agent_frame(const Eigen::Vector2d& gps, double compass,
                                      const Eigen::Vector2d& point) {
  const Eigen::Vector2d d = point - gps;
  const double c = std::cos(compass), s = std::sin(compass);
  return {c * d.x() - s * d.y(), s * d.x() + c * d.y()};
}

// The inverse of to_agent_frame.
inline Eigen::Vector2d from_agent_frame(const Eigen::Vector2d& gps, double compass,
                                        const Eigen::Vector2d& ahead_right) {
  const double c = std::cos(compass), s = std::sin(compass);
  const double f = ahead_right.x(), r = ahead_right.y();
  return gps + Eigen::Vector2d(c * f + s * r, -s * f + c * r);
}

}  // namespace unscene
