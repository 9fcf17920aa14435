// What an agent sees: the sensors' images, GPS and compass relative to the episode's start
// (Habitat's EpisodicGPSSensor and EpisodicCompassSensor), the target room type and the
// previous action. Nothing else about the world reaches an agent, except through the
// explicitly named GroundTruth interface that oracle agents are given.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "sim/geometry.h"
#include "sim/motion.h"
#include "sim/room_types.h"

namespace unscene {

struct Observation {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // height x width x 3, row-major, sRGB; empty without sensors
  std::vector<float> depth;  // height x width, metres clipped to [0, 10] and divided by 10
  // Position in the start frame: (forward, right) of the start pose, metres; as Habitat's
  // 2-D GPS, [-z, x] after rotating into the start frame.
  Eigen::Vector2d gps = Eigen::Vector2d::Zero();
  double compass = 0;  // heading relative to the start, radians, left turns positive
  RoomType target = RoomType::bathroom;
  std::optional<Action> previous_action;
  int step = 0;  // actions taken so far
};

// Fills the images of an observation. The renderers of render/ implement it; sim never
// depends on them (docs/architecture.md).
class Scene;
class Sensors {
 public:
  virtual ~Sensors() = default;
  virtual void render(const Scene& scene, const Pose& pose, Observation& observation) = 0;
};

}  // namespace unscene
