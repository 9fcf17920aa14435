// Agent pose and the discrete action space of Habitat PointNav: MOVE_FORWARD 0.25 m,
// TURN_LEFT / TURN_RIGHT 10 degrees, STOP. Yaw is about +Y (counter-clockwise seen from
// above, i.e. a left turn increases it); at yaw 0 the agent faces -Z.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "sim/geometry.h"
#include "sim/navmesh.h"

namespace unscene {

enum class Action { stop = 0, move_forward = 1, turn_left = 2, turn_right = 3 };

std::string_view name_of(Action action);
std::optional<Action> parse_action(std::string_view name);

struct MotionSettings {
  double forward_step = 0.25;
  double turn_deg = 10;
};

struct Pose {
  Vec3 position = Vec3::Zero();
  double yaw = 0;  // radians

  // Unit vector the agent faces, on the floor plane.
  Vec3 forward() const { return {-std::sin(yaw), 0, -std::cos(yaw)}; }
};

// Habitat's file convention for a yaw-only rotation: [x, y, z, w] = [0, sin(a/2), 0, cos(a/2)].
std::array<double, 4> yaw_to_quaternion(double yaw);
// The yaw of a quaternion [x, y, z, w]; nullopt unless it is a unit rotation about +Y.
std::optional<double> quaternion_to_yaw(const std::array<double, 4>& q, double tolerance = 1e-3);

// Wraps an angle into (-pi, pi].
double wrap_angle(double radians);

struct MotionResult {
  Pose pose;
  bool collided = false;
};

// Applies one action. Turns never collide; a forward step slides along walls.
MotionResult apply_action(const NavMesh& navmesh, const Pose& pose, Action action,
                          const MotionSettings& settings = {});

}  // namespace unscene
