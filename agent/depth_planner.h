// The classical point navigator (`--nav planner`), which uses no ground truth: every step
// the depth image is projected into the episode frame with GPS and compass and
// accumulated in an occupancy grid; A* plans from the agent to the goal over it (unknown
// cells count as free, obstacles are inflated by the agent's radius), and the agent turns
// towards, or steps to, a waypoint on the plan. A forward step that barely moved marks the
// cells ahead as obstacles, which the plan never enters, even next to the agent. It stops within `goal_radius` of the goal, or, when the goal
// cannot be reached (inside a wall, outside the house), once it stands as near to it as
// the map lets it, or after 100 steps in which its route to the goal got no shorter.
#pragma once

#include <optional>
#include <vector>

#include "agent/navigator.h"
#include "sim/map_grid.h"

namespace unscene {

struct DepthPlannerSettings {
  // The depth camera, as the renderer's defaults (render/camera.h).
  double hfov_deg = 90;
  double sensor_height = 1.25;
  double max_depth = 10;
  double range = 5;                  // depth beyond this is not mapped, metres
  int pixel_stride = 2;              // every n-th row and column is projected
  double obstacle_min_height = 0.2;  // above the floor the agent stands on, metres
  double obstacle_max_height = 1.6;  // the agent is 1.5 m tall
  double cell = 0.1;                 // occupancy cell, metres
  double extent = 48;                // the grid's side, centred on the start, metres
  double agent_radius = 0.1;
  double clearance = 0.3;           // cells nearer an obstacle than this cost more
  double goal_radius = 0.2;         // Habitat PointNav's success distance
  double waypoint_distance = 0.75;  // along the plan, metres
  double turn_tolerance_deg = 7.5;
  double forward_step = 0.25;
  double turn_deg = 10;
  // A goal no farther than this from where the current goal was set is the same goal: its
  // progress (and the patience with a route that got no shorter) carries over. An agent that
  // predicts its point again every few steps moves it by a few cells each time; were each
  // move a new goal, two points a turn apart could keep it turning on the spot between them
  // to the end of the episode.
  double same_goal = 0.2;
};

class DepthPlanner : public Navigator {
 public:
  explicit DepthPlanner(DepthPlannerSettings settings = {});
  void reset() override;
  Action act(const Observation& observation, const Eigen::Vector2d& goal) override;
  void describe(AgentDebug& debug) const override;

  // For tests and pictures: the grid (x = forward, z = right of the start) and its cells,
  // 0 unknown, 1 free, 2 occupied.
  const MapGrid& grid() const { return grid_; }
  const std::vector<uint8_t>& cells() const { return cells_; }

 private:
  void integrate(const Observation& observation);
  void mark_bump(const Observation& observation);
  std::vector<Cell> plan(const Cell& from, const Cell& goal) const;
  void inflate_around(const Cell& c);
  Vec2 to_map(const Eigen::Vector2d& gps) const { return {gps.x(), gps.y()}; }

  DepthPlannerSettings s_;
  MapGrid grid_;
  std::vector<uint8_t> cells_;
  std::vector<uint8_t> blocked_;  // occupied, dilated by the agent's radius
  std::vector<float> near_wall_;  // extra cost near obstacles
  std::optional<Eigen::Vector2d> last_gps_;
  std::optional<Action> last_action_;
  std::vector<Eigen::Vector2d> path_;
  std::optional<Eigen::Vector2d> waypoint_;
  std::optional<Eigen::Vector2d> goal_;
  double best_distance_ = 0;  // the shortest remaining route to the goal so far
  int no_progress_ = 0;
};

}  // namespace unscene
