#include "agent/room_nav_agent.h"

#include <algorithm>

#include "agent/dataset.h"
#include "sim/episode_frame.h"
#include "sim/error.h"
#include "sim/topdown.h"

namespace unscene {
namespace {

constexpr int kRoomClass = 2;

}  // namespace

float target_belief_here(const BeliefMaps& beliefs, RoomType target) {
  const int type = static_cast<int>(index_of(target));
  const int centre = beliefs.size / 2;
  float sum = 0;
  for (int row = centre - 1; row <= centre; ++row)
    for (int col = centre - 1; col <= centre; ++col) sum += beliefs.at(type, kRoomClass, row, col);
  return sum / 4;
}

std::optional<Eigen::Vector2d> deeper_inside(const BeliefMaps& beliefs, RoomType target,
                                             const Eigen::Vector2d& gps, double compass,
                                             float threshold, double margin, double reach) {
  require(margin >= 0.3, "the margin inside a room must be at least 0.3 m");
  const int type = static_cast<int>(index_of(target));
  const double cell = EgoCropSettings().size_m / beliefs.size;
  const double middle = beliefs.size / 2.0 - 0.5;
  // Whether every cell whose centre lies within `margin` of (row, col) is of the room.
  const double radius = margin / cell;
  const int span = static_cast<int>(std::ceil(radius)) + 1;
  const auto deep = [&](double row, double col) {
    const int r0 = static_cast<int>(std::floor(row)), c0 = static_cast<int>(std::floor(col));
    for (int r = r0 - span; r <= r0 + span; ++r)
      for (int c = c0 - span; c <= c0 + span; ++c) {
        if ((r - row) * (r - row) + (c - col) * (c - col) > radius * radius) continue;
        if (r < 0 || c < 0 || r >= beliefs.size || c >= beliefs.size ||
            beliefs.at(type, kRoomClass, r, c) < threshold)
          return false;
      }
    return true;
  };
  if (deep(middle, middle)) return std::nullopt;
  // The nearest deep cell within `reach` (of cells as near, the last in row-major order).
  std::optional<Eigen::Vector2d> best;
  double best_distance = reach;
  const int first = static_cast<int>(std::floor(middle - reach / cell));
  const int last = static_cast<int>(std::ceil(middle + reach / cell));
  for (int r = first; r <= last; ++r)
    for (int c = first; c <= last; ++c) {
      const Eigen::Vector2d ahead_right((middle - r) * cell, (c - middle) * cell);
      if (ahead_right.norm() > best_distance || !deep(r, c)) continue;
      best_distance = ahead_right.norm();
      best = from_agent_frame(gps, compass, ahead_right);
    }
  return best;
}

BeliefMaps exclude_places(const BeliefMaps& beliefs, RoomType target, const Eigen::Vector2d& gps,
                          double compass, const std::vector<Eigen::Vector2d>& places,
                          double radius) {
  BeliefMaps out = beliefs;
  const int type = static_cast<int>(index_of(target));
  const double cell = EgoCropSettings().size_m / beliefs.size;
  const double middle = beliefs.size / 2.0 - 0.5;
  for (const Eigen::Vector2d& place : places) {
    // The place in the crop, rows ahead-to-behind and columns left-to-right (sim/topdown.h).
    const Eigen::Vector2d ahead_right = to_agent_frame(gps, compass, place);
    const double row = middle - ahead_right.x() / cell, col = middle + ahead_right.y() / cell;
    const double reach = radius / cell;
    const int r0 = std::max(0, static_cast<int>(std::floor(row - reach)));
    const int r1 = std::min(beliefs.size - 1, static_cast<int>(std::ceil(row + reach)));
    const int c0 = std::max(0, static_cast<int>(std::floor(col - reach)));
    const int c1 = std::min(beliefs.size - 1, static_cast<int>(std::ceil(col + reach)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        if ((r - row) * (r - row) + (c - col) * (c - col) > reach * reach) continue;
        float& room = out.at(type, kRoomClass, r, c);
        out.at(type, 1, r, c) += room;
        room = 0;
      }
  }
  return out;
}

void PointTracker::reset() {
  if (mapper_) mapper_->reset();
  point_.reset();
  beliefs_.reset();
}

const Eigen::Vector2d& PointTracker::update(const Observation& o) {
  if (mapper_) beliefs_ = mapper_->update(o);
  if (!point_ || schedule_.due(o.step))
    point_ = predictor_->predict(o, beliefs_ ? &*beliefs_ : nullptr);
  return *point_;
}

void RoomNavAgent::reset(const Observation&) {
  if (mapper_) mapper_->reset();
  navigator_->reset();
  point_.reset();
  beliefs_.reset();
  refused_.clear();
  settle_.reset();
  settle_left_ = 0;
  recent_.clear();
  hold_until_ = -1;
}

Eigen::Vector2d RoomNavAgent::predict(const Observation& o) const {
  if (!beliefs_ || refused_.empty()) return predictor_->predict(o, beliefs_ ? &*beliefs_ : nullptr);
  const BeliefMaps excluded =
      exclude_places(*beliefs_, o.target, o.gps, o.compass, refused_, check_.exclusion_radius);
  return predictor_->predict(o, &excluded);
}

Action RoomNavAgent::act(const Observation& o) {
  if (mapper_) beliefs_ = mapper_->update(o);
  if (settle_) return settle(o);
  const bool hold = holds_point(o);
  if (!point_ || (schedule_.due(o.step) && !hold)) point_ = predict(o);
  const bool checks = check_.enabled && beliefs_;
  if (checks && target_belief_here(*beliefs_, o.target) >= check_.stop_above) return Action::stop;
  const Action action = navigator_->act(o, *point_);
  if (action != Action::stop || !checks) return action;
  return checked_stop(o);
}

Action RoomNavAgent::checked_stop(const Observation& o) {
  if (static_cast<int>(refused_.size()) >= check_.max_refusals) return Action::stop;
  if (target_belief_here(*beliefs_, o.target) >= check_.refuse_below) {
    if (check_.inside_margin <= 0) return Action::stop;
    settle_ = deeper_inside(*beliefs_, o.target, o.gps, o.compass, check_.refuse_below,
                            check_.inside_margin, check_.settle_reach);
    if (!settle_) return Action::stop;
    settle_left_ = check_.settle_steps;
    return settle(o);
  }
  // The maps say the agent is not in the target room: remember the place, aim elsewhere.
  refused_.push_back(o.gps);
  point_ = predict(o);
  const Action action = navigator_->act(o, *point_);
  // Still nothing better in reach: turn, to see more.
  return action == Action::stop ? Action::turn_left : action;
}

Action RoomNavAgent::settle(const Observation& o) {
  const Action action = navigator_->act(o, *settle_);
  return --settle_left_ <= 0 ? Action::stop : action;
}

bool RoomNavAgent::holds_point(const Observation& o) {
  if (schedule_.hold_steps <= 0) return false;
  // The steps held count towards no window: when the hold ends, the point is predicted again
  // for at least stuck_steps steps, wherever the agent stands.
  if (o.step < hold_until_) return true;
  recent_.push_back(o.gps);
  if (static_cast<int>(recent_.size()) > schedule_.stuck_steps + 1) recent_.pop_front();
  const bool stuck = static_cast<int>(recent_.size()) > schedule_.stuck_steps &&
                     std::all_of(recent_.begin(), recent_.end(), [&](const Eigen::Vector2d& p) {
                       return (p - o.gps).norm() <= schedule_.stuck_radius;
                     });
  if (!stuck) return false;
  hold_until_ = o.step + schedule_.hold_steps;
  recent_.clear();
  return true;
}

AgentDebug RoomNavAgent::debug() const {
  AgentDebug d;
  d.predicted_point = point_;
  d.beliefs = beliefs_;
  navigator_->describe(d);
  return d;
}

}  // namespace unscene
