// Point predictors: a point inside the target room, in the episode frame. The learned heatmap
// is in agent/learned.h; the oracle hands over the episode's aim point (P_GT moved 0.5 m
// inside its room, docs/metrics.md).
#pragma once

#include "agent/belief_maps.h"
#include "sim/episode_frame.h"
#include "sim/ground_truth.h"
#include "sim/observation.h"

namespace unscene {

class PointPredictor {
 public:
  virtual ~PointPredictor() = default;
  // `beliefs` is null for predictors that use no maps.
  virtual Eigen::Vector2d predict(const Observation& observation, const BeliefMaps* beliefs) = 0;
};

class OraclePointPredictor : public PointPredictor {
 public:
  explicit OraclePointPredictor(const GroundTruth& truth)
      : point_(EpisodeFrame(truth.episode().start_pose()).from_world(truth.aim_position())) {}
  Eigen::Vector2d predict(const Observation&, const BeliefMaps*) override { return point_; }

 private:
  Eigen::Vector2d point_;
};

}  // namespace unscene
