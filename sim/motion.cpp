#include "sim/motion.h"

#include <cmath>

namespace unscene {

std::string_view name_of(Action action) {
  switch (action) {
    case Action::stop: return "STOP";
    case Action::move_forward: return "MOVE_FORWARD";
    case Action::turn_left: return "TURN_LEFT";
    case Action::turn_right: return "TURN_RIGHT";
  }
  return "STOP";
}

std::optional<Action> parse_action(std::string_view name) {
  for (Action a : {Action::stop, Action::move_forward, Action::turn_left, Action::turn_right})
    if (name_of(a) == name) return a;
  return std::nullopt;
}

std::array<double, 4> yaw_to_quaternion(double yaw) {
  return {0.0, std::sin(yaw / 2), 0.0, std::cos(yaw / 2)};
}

std::optional<double> quaternion_to_yaw(const std::array<double, 4>& q, double tolerance) {
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1) > tolerance) return std::nullopt;
  if (std::abs(q[0]) > tolerance || std::abs(q[2]) > tolerance) return std::nullopt;
  return wrap_angle(2 * std::atan2(q[1], q[3]));
}

double wrap_angle(double radians) {
  double a = std::fmod(radians + M_PI, 2 * M_PI);
  if (a <= 0) a += 2 * M_PI;
  return a - M_PI;
}

MotionResult apply_action(const NavMesh& navmesh, const Pose& pose, Action action,
                          const MotionSettings& settings) {
  MotionResult result{pose, false};
  const double turn = settings.turn_deg * M_PI / 180.0;
  switch (action) {
    case Action::stop: break;
    case Action::turn_left: result.pose.yaw = wrap_angle(pose.yaw + turn); break;
    case Action::turn_right: result.pose.yaw = wrap_angle(pose.yaw - turn); break;
    case Action::move_forward: {
      const StepResult step =
          navmesh.try_step(pose.position, pose.position + settings.forward_step * pose.forward());
      result.pose.position = step.position;
      result.collided = step.collided;
      break;
    }
  }
  return result;
}

}  // namespace unscene
