// Per-episode RoomNav metrics and the failure categories (docs/metrics.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/motion.h"
#include "sim/room_types.h"

namespace unscene {

enum class Outcome {
  success,      // STOP at least 0.2 m inside a room of the target type
  near_target,  // STOP within 1 m (geodesic) of the target region, but not inside it
  wrong_room,   // STOP inside a room of another target type
  elsewhere,    // STOP anywhere else (hallway, entryway, closet, ...)
  stuck,        // no STOP; most of the last actions collided, with little progress
  timeout,      // no STOP within the action budget
  agent_error,  // an external agent broke the protocol (crashed, hung, garbage, bad action)
};
constexpr int kNumOutcomes = 7;
std::string_view name_of(Outcome outcome);

// One entry per step: the pose after the action (t = 0 is the start, with no action).
struct TrajectoryStep {
  int t = 0;
  Pose pose;
  std::optional<Action> action;
  bool collided = false;
};

struct EpisodeMetrics {
  bool success = false;
  double spl = 0;
  double path_length = 0;        // p: sum of per-step Euclidean displacements
  double geodesic_distance = 0;  // l
  double final_distance = 0;     // geodesic distance from the last position to the target region
  int steps = 0;
  int collisions = 0;
  bool called_stop = false;
  std::optional<RoomType> stopped_in;  // room type at the last position
  Outcome outcome = Outcome::timeout;
  // The agent's own quality, where it has the part (filled by the run driver):
  std::optional<double> point_error;  // mean |predicted point - P_GT| over steps, metres
  // Belief-map cells counted by [true class][predicted class], over every type and step.
  std::optional<std::array<int64_t, 9>> map_confusion;
  std::optional<std::string> agent_error;  // what an external agent did wrong (agent_error)
};

// Mean IoU of the three classes from a confusion count [truth * 3 + prediction], percent.
double confusion_miou(const std::array<int64_t, 9>& confusion);

constexpr int kStuckWindow = 20;

// success: stop called inside the target region. final_distance: to the target region.
EpisodeMetrics compute_metrics(const std::vector<TrajectoryStep>& trajectory, double l,
                               bool success, double final_distance,
                               std::optional<RoomType> stopped_in);

// RoomNav SPL = S * l / max(l, p).
inline double room_nav_spl(bool success, double l, double p) {
  return success ? l / std::max(l, p) : 0.0;
}

}  // namespace unscene
