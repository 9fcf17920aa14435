#include "sim/env.h"

#include <cassert>

#include "sim/episode_frame.h"

namespace unscene {

Env::Env(const House& house, Sensors* sensors, EnvSettings settings)
    : house_(&house), sensors_(sensors), settings_(settings) {}

Observation Env::reset(const Episode& episode) {
  episode_ = episode;
  const Vec3 start = house_->navmesh.snap(episode.start_position).value_or(episode.start_position);
  start_ = pose_ = Pose{start, episode.start_yaw};
  ground_truth_ = std::make_unique<GroundTruth>(*house_, episode_, pose_);
  done_ = false;
  trajectory_.assign(1, TrajectoryStep{0, pose_, std::nullopt, false});
  return observe(std::nullopt);
}

Observation Env::step(Action action) {
  assert(!done_ && "step() after the episode ended");
  const MotionResult moved = apply_action(house_->navmesh, pose_, action, settings_.motion);
  pose_ = moved.pose;
  trajectory_.push_back({static_cast<int>(trajectory_.size()), pose_, action, moved.collided});
  if (action == Action::stop || static_cast<int>(trajectory_.size()) - 1 >= settings_.max_steps)
    done_ = true;
  return observe(action);
}

Observation Env::observe(std::optional<Action> previous) const {
  Observation o;
  const EpisodeFrame frame(start_);
  o.gps = frame.from_world(pose_.position);
  o.compass = frame.compass(pose_.yaw);
  o.target = episode_.target;
  o.previous_action = previous;
  o.step = static_cast<int>(trajectory_.size()) - 1;
  if (sensors_) sensors_->render(house_->scene, pose_, o);
  return o;
}

EpisodeMetrics Env::metrics() const {
  const Vec3& last = pose_.position;
  const auto room = house_->scene.room_at(last);
  std::optional<RoomType> stopped_in;
  if (room) stopped_in = house_->plan().rooms[*room].type;
  return compute_metrics(trajectory_, episode_.geodesic_distance,
                         ground_truth_->in_target_region(last),
                         ground_truth_->distance_to_target(last), stopped_in);
}

}  // namespace unscene
