#include "viewer/cli/pose_option.h"

#include <cmath>
#include <sstream>

#include "sim/error.h"
#include "sim/random.h"

namespace unscene {
namespace {

// Plans keep every coordinate within this (docs/formats.md): no pose can lie further out.
constexpr double kMaxPositionM = 1e4;

}  // namespace

Vec3 parse_position(const std::string& text) {
  std::stringstream in(text);
  Vec3 p;
  char c1 = 0, c2 = 0;
  if (!(in >> p.x() >> c1 >> p.y() >> c2 >> p.z()) || c1 != ',' || c2 != ',' || !in.eof())
    throw UsageError("--position must be X,Y,Z (metres), not '" + text + "'");
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxPositionM)
    throw UsageError("--position coordinates must be finite and within " +
                     std::to_string(static_cast<int>(kMaxPositionM)) + " m, not '" + text + "'");
  return p;
}

void check_pose_options(const std::string& position, double yaw_deg) {
  if (!std::isfinite(yaw_deg) || std::abs(yaw_deg) > 360)
    throw UsageError("--yaw must be a number of degrees in [-360, 360], not " +
                     std::to_string(yaw_deg));
  if (!position.empty()) parse_position(position);
}

Pose chosen_pose(const House& house, const std::string& house_file, const std::string& position,
                 double yaw_deg, uint64_t seed) {
  check_pose_options(position, yaw_deg);
  Pose pose;
  pose.yaw = yaw_deg * M_PI / 180.0;
  if (position.empty()) {
    Rng rng(seed);
    pose.position = house.navmesh.random_point(rng);
    return pose;
  }
  const Vec3 requested = parse_position(position);
  if (!house.navmesh.is_navigable(requested, 0.1))
    throw Error(house_file + ": position " + position + " is off the navmesh");
  pose.position = *house.navmesh.snap(requested);
  return pose;
}

}  // namespace unscene
