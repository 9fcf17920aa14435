// The shortest-path oracle as a point navigator (`--nav oracle`): the greedy geodesic
// follower on the navmesh, given the goal in the episode frame. The goal is snapped onto
// the navmesh as a PointNav goal is; one farther than Habitat's snap box from any
// navigable point cannot be reached, and the navigator stops.
#pragma once

#include "agent/geodesic_follower.h"
#include "agent/navigator.h"
#include "sim/episode_frame.h"

namespace unscene {

class OracleNavigator : public Navigator {
 public:
  explicit OracleNavigator(const GroundTruth& truth)
      : truth_(truth), frame_(truth.episode().start_pose()), follower_(truth) {}
  void reset() override { follower_.reset(); }
  Action act(const Observation&, const Eigen::Vector2d& goal) override {
    const auto world = truth_.navmesh().snap(frame_.to_world(goal));
    if (!world) return Action::stop;
    return follower_.next(truth_.pose(), *world);
  }

 private:
  const GroundTruth& truth_;
  EpisodeFrame frame_;
  GeodesicFollower follower_;
};

}  // namespace unscene
