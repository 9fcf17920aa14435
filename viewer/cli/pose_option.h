// The pose that `unscene snapshot` and `unscene figure crops` draw: --position X,Y,Z (snapped
// onto the navmesh) and --yaw DEG, or without a position a seeded random navigable point.
#pragma once

#include <cstdint>
#include <string>

#include "sim/house.h"
#include "sim/motion.h"

namespace unscene {

// "X,Y,Z" in metres; throws UsageError naming the text otherwise.
Vec3 parse_position(const std::string& text);

// Throws UsageError for a position that is not three finite numbers within 1e4 m, or a yaw
// that is not finite or outside [-360, 360] degrees; before the house is built.
void check_pose_options(const std::string& position, double yaw_deg);

// Checks the options as check_pose_options does; throws Error naming `house_file` when the position
// is off the navmesh.
Pose chosen_pose(const House& house, const std::string& house_file, const std::string& position,
                 double yaw_deg, uint64_t seed);

}  // namespace unscene
