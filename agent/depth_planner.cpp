#include "agent/depth_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "sim/episode_frame.h"

namespace unscene {
namespace {

constexpr uint8_t kUnknown = 0, kFree = 1, kOccupied = 2;
constexpr double kPi = 3.14159265358979323846;
constexpr double kFloorHeight = 0.1;  // points lower than this above the floor are floor
constexpr int kPatience = 100;        // steps without a shorter route before giving up

}  // namespace

DepthPlanner::DepthPlanner(DepthPlannerSettings settings) : s_(settings) {
  const double half = s_.extent / 2;
  grid_ = MapGrid::covering(Rect{Vec2(-half, -half), Vec2(half, half)}, s_.cell);
  reset();
}

void DepthPlanner::reset() {
  cells_.assign(grid_.size(), kUnknown);
  blocked_.assign(grid_.size(), 0);
  near_wall_.assign(grid_.size(), 0);
  last_gps_.reset();
  last_action_.reset();
  path_.clear();
  waypoint_.reset();
  goal_.reset();
  best_distance_ = std::numeric_limits<double>::infinity();
  no_progress_ = 0;
}

void DepthPlanner::inflate_around(const Cell& c) {
  const int hard = static_cast<int>(std::ceil(s_.agent_radius / s_.cell));
  const int soft = static_cast<int>(std::ceil(s_.clearance / s_.cell));
  for (int dr = -soft; dr <= soft; ++dr)
    for (int dc = -soft; dc <= soft; ++dc) {
      const Cell n{c.row + dr, c.col + dc};
      if (!grid_.in_bounds(n)) continue;
      const double d = std::hypot(dr, dc) * s_.cell;
      const int i = grid_.index(n);
      if (std::max(std::abs(dr), std::abs(dc)) <= hard) blocked_[i] = 1;
      const float cost = static_cast<float>(3 * std::max(0.0, 1 - d / s_.clearance));
      near_wall_[i] = std::max(near_wall_[i], cost);
    }
}

void DepthPlanner::integrate(const Observation& o) {
  if (o.depth.empty()) return;
  const double tan_x = std::tan(s_.hfov_deg * kPi / 360);
  const double tan_y = tan_x * o.height / o.width;
  for (int v = s_.pixel_stride / 2; v < o.height; v += s_.pixel_stride)
    for (int u = s_.pixel_stride / 2; u < o.width; u += s_.pixel_stride) {
      const double d = o.depth[static_cast<size_t>(v) * o.width + u];
      if (d <= 0 || d >= 0.999) continue;  // nothing within the sensor's range
      const double ahead = d * s_.max_depth;
      if (ahead > s_.range) continue;
      const double right = ((u + 0.5) / o.width * 2 - 1) * tan_x * ahead;
      const double up = (1 - (v + 0.5) / o.height * 2) * tan_y * ahead;
      const double height = s_.sensor_height + up;
      if (height > s_.obstacle_max_height) continue;
      const Eigen::Vector2d p = from_agent_frame(o.gps, o.compass, {ahead, right});
      const Cell c = grid_.world_to_cell(to_map(p));
      if (!grid_.in_bounds(c)) continue;
      uint8_t& cell = cells_[grid_.index(c)];
      if (height >= s_.obstacle_min_height) {
        if (cell != kOccupied) inflate_around(c);
        cell = kOccupied;
      } else if (height < kFloorHeight && cell == kUnknown) {
        cell = kFree;
      }
    }
}

void DepthPlanner::mark_bump(const Observation& o) {
  if (!last_gps_ || last_action_ != Action::move_forward) return;
  if ((o.gps - *last_gps_).norm() >= 0.4 * s_.forward_step) return;
  // Something the depth image missed (low, thin or beside the view) stopped the agent: the
  // cells ahead, from the one next to the agent's to the agent's radius beyond it, are
  // obstacles (the plan may lead out of an inflated cell next to the agent, never into one
  // of these).
  for (double ahead : {s_.cell, s_.agent_radius + s_.cell})
    for (double right : {-s_.cell, 0.0, s_.cell}) {
      const Cell c =
          grid_.world_to_cell(to_map(from_agent_frame(o.gps, o.compass, {ahead, right})));
      if (!grid_.in_bounds(c) || c == grid_.world_to_cell(to_map(o.gps)) ||
          cells_[grid_.index(c)] == kOccupied)
        continue;
      cells_[grid_.index(c)] = kOccupied;
      inflate_around(c);
    }
}

// A* over 8-connected cells; returns the cells from `from` to `goal`, or, when the goal
// cannot be reached, to the reached cell nearest it.
std::vector<Cell> DepthPlanner::plan(const Cell& from, const Cell& goal) const {
  const int n = grid_.size();
  std::vector<float> g(n, std::numeric_limits<float>::infinity());
  std::vector<int> parent(n, -1);
  std::vector<uint8_t> closed(n, 0);
  auto heuristic = [&](const Cell& c) {
    const double dr = std::abs(c.row - goal.row), dc = std::abs(c.col - goal.col);
    return static_cast<float>(std::max(dr, dc) + (std::sqrt(2.0) - 1) * std::min(dr, dc));
  };
  using Entry = std::pair<float, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const int start = grid_.index(from), target = grid_.index(goal);
  g[start] = 0;
  open.push({heuristic(from), start});
  int nearest = start;
  float nearest_h = heuristic(from);
  while (!open.empty()) {
    const int i = open.top().second;
    open.pop();
    if (closed[i]) continue;
    closed[i] = 1;
    const Cell c{i / grid_.cols, i % grid_.cols};
    const float h = heuristic(c);
    if (h < nearest_h) nearest_h = h, nearest = i;
    if (i == target) break;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if (!dr && !dc) continue;
        const Cell m{c.row + dr, c.col + dc};
        if (!grid_.in_bounds(m)) continue;
        const int j = grid_.index(m);
        // The agent may leave an inflated cell it stands in, never enter a new one, nor an
        // obstacle next to it.
        const bool near_start =
            std::max(std::abs(m.row - from.row), std::abs(m.col - from.col)) <= 1 &&
            cells_[j] != kOccupied;
        if (closed[j] || (blocked_[j] && !near_start)) continue;
        const float step = (dr && dc ? std::sqrt(2.0f) : 1.0f) * (1 + near_wall_[j]);
        if (g[i] + step < g[j]) {
          g[j] = g[i] + step;
          parent[j] = i;
          open.push({g[j] + heuristic(m), j});
        }
      }
  }
  std::vector<Cell> cells;
  for (int i = closed[target] ? target : nearest; i != -1; i = parent[i])
    cells.push_back({i / grid_.cols, i % grid_.cols});
  std::reverse(cells.begin(), cells.end());
  return cells;
}

Action DepthPlanner::act(const Observation& o, const Eigen::Vector2d& goal) {
  mark_bump(o);
  integrate(o);
  last_gps_ = o.gps;
  const Cell from = grid_.world_to_cell(to_map(o.gps));
  Cell to = grid_.world_to_cell(to_map(goal));
  // A goal off the grid is approached along the straight line to it.
  if (!grid_.in_bounds(to)) {
    const Eigen::Vector2d d = goal - o.gps;
    const double reach = s_.extent / 2 - 1;
    const Eigen::Vector2d clipped = o.gps + d * std::min(1.0, reach / std::max(d.norm(), 1e-9));
    to = grid_.world_to_cell(to_map(clipped));
  }
  // A goal inside an obstacle's inflation is moved to the nearest free cell within 1 m.
  if (blocked_[grid_.index(to)]) {
    const int reach = static_cast<int>(1 / s_.cell);
    int best = std::numeric_limits<int>::max();
    Cell moved = to;
    for (int dr = -reach; dr <= reach; ++dr)
      for (int dc = -reach; dc <= reach; ++dc) {
        const Cell c{to.row + dr, to.col + dc};
        if (grid_.in_bounds(c) && !blocked_[grid_.index(c)] && dr * dr + dc * dc < best)
          best = dr * dr + dc * dc, moved = c;
      }
    to = moved;
  }
  auto finish = [&](Action a) {
    last_action_ = a;
    return a;
  };
  if ((goal - o.gps).norm() < s_.goal_radius) return finish(Action::stop);
  if (!grid_.in_bounds(from)) return finish(Action::stop);

  const std::vector<Cell> cells = plan(from, to);
  path_.clear();
  for (const Cell& c : cells) {
    const Vec2 p = grid_.cell_to_world(c);
    path_.push_back({p.x(), p.y()});
  }
  if (cells.size() <= 1) {
    waypoint_.reset();
    return finish(Action::stop);  // as near as the map lets it get
  }
  // Give up on a goal whose remaining route (the plan, then straight on to the goal) has
  // stopped getting shorter; a new goal starts afresh.
  double remaining = (path_.back() - goal).norm();
  for (size_t i = 1; i < path_.size(); ++i) remaining += (path_[i] - path_[i - 1]).norm();
  if (!goal_ || (*goal_ - goal).norm() > s_.same_goal) {
    goal_ = goal;
    best_distance_ = remaining;
    no_progress_ = 0;
  } else if (remaining < best_distance_ - s_.cell) {
    best_distance_ = remaining;
    no_progress_ = 0;
  } else if (++no_progress_ > kPatience) {
    return finish(Action::stop);
  }
  // The waypoint: the first plan point waypoint_distance along it; at the end of a plan
  // that reaches the goal's cell, the goal itself.
  Eigen::Vector2d waypoint =
      cells.back() == to && to == grid_.world_to_cell(to_map(goal)) ? goal : path_.back();
  double along = 0;
  for (size_t i = 1; i < path_.size(); ++i) {
    along += (path_[i] - path_[i - 1]).norm();
    if (along >= s_.waypoint_distance) {
      waypoint = path_[i];
      break;
    }
  }
  waypoint_ = waypoint;
  const Eigen::Vector2d local = to_agent_frame(o.gps, o.compass, waypoint);
  const double angle = std::atan2(local.y(), local.x()) * 180 / kPi;  // right positive
  if (angle > s_.turn_tolerance_deg) return finish(Action::turn_right);
  if (angle < -s_.turn_tolerance_deg) return finish(Action::turn_left);
  return finish(Action::move_forward);
}

void DepthPlanner::describe(AgentDebug& debug) const {
  debug.waypoint = waypoint_;
  debug.plan = path_;
}

}  // namespace unscene
