// The RoomNav environment: reset to an episode, step with actions, read observations.
// Motion follows Habitat (sim/motion.h); the episode ends on STOP or after max_steps
// actions. Sensors, when given, fill the observation's images.
#pragma once

#include <memory>

#include "sim/ground_truth.h"
#include "sim/metrics.h"
#include "sim/observation.h"

namespace unscene {

struct EnvSettings {
  int max_steps = 500;
  MotionSettings motion;
};

class Env {
 public:
  explicit Env(const House& house, Sensors* sensors = nullptr, EnvSettings settings = {});
  // Its GroundTruth points at the Env's own pose and episode, so it stays where it is.
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  // The Env keeps its own copy of the episode; the argument may be a temporary.
  Observation reset(const Episode& episode);
  // Must not be called once done().
  Observation step(Action action);

  bool done() const { return done_; }
  const Pose& pose() const { return pose_; }
  const Episode& episode() const { return episode_; }
  const std::vector<TrajectoryStep>& trajectory() const { return trajectory_; }
  // For oracle agents only (docs/architecture.md).
  const GroundTruth& ground_truth() const { return *ground_truth_; }
  const House& house() const { return *house_; }

  // The episode's metrics; meaningful once done().
  EpisodeMetrics metrics() const;

 private:
  Observation observe(std::optional<Action> previous) const;

  const House* house_;
  Sensors* sensors_;
  EnvSettings settings_;
  Episode episode_;
  std::unique_ptr<GroundTruth> ground_truth_;
  Pose start_;
  Pose pose_;
  bool done_ = true;
  std::vector<TrajectoryStep> trajectory_;
};

}  // namespace unscene
