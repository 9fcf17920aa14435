// The agent interface. An agent sees only Observations (which carry the previous action);
// oracle agents are additionally handed a GroundTruth when they are made (agent/presets.h).
// debug() exposes what the agent believes, for records and pictures.
#pragma once

#include <optional>
#include <vector>

#include "agent/belief_maps.h"
#include "sim/geometry.h"
#include "sim/observation.h"

namespace unscene {

// Points are in the episode frame (sim/episode_frame.h), the only frame an agent knows.
struct AgentDebug {
  std::optional<Eigen::Vector2d> predicted_point;  // the point-goal it is heading for
  std::optional<Eigen::Vector2d> waypoint;         // the next point of its plan
  std::vector<Eigen::Vector2d> plan;               // the path it intends to follow
  std::optional<BeliefMaps> beliefs;               // a mapper's belief maps, when it has one
};

class Agent {
 public:
  virtual ~Agent() = default;
  // Called with the first observation of an episode.
  virtual void reset(const Observation& first) = 0;
  virtual Action act(const Observation& observation) = 0;
  virtual AgentDebug debug() const { return {}; }
};

}  // namespace unscene
