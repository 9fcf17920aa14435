// Point navigators: given a goal point in the episode frame, the next action. The classical
// depth planner (agent/depth_planner.h) uses only the observation; the oracle navigator
// (agent/oracle_navigator.h) follows the navmesh geodesic through a GroundTruth.
#pragma once

#include "agent/agent.h"
#include "sim/observation.h"

namespace unscene {

class Navigator {
 public:
  virtual ~Navigator() = default;
  virtual void reset() = 0;
  // The next action towards `goal` (episode frame), STOP once it judges it has arrived.
  virtual Action act(const Observation& observation, const Eigen::Vector2d& goal) = 0;
  // Fills the waypoint and plan of an agent's debug view.
  virtual void describe(AgentDebug&) const {}
};

}  // namespace unscene
