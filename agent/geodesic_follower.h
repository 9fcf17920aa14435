// The greedy geodesic follower, the usual oracle navigator (as habitat-sim's): every step
// it re-plans, stops when the remaining geodesic distance is under the goal radius
// (0.75 x the forward step), and otherwise scores the primitives "turn n times, then step
// forward" for both turn directions by geodesic progress per metre, less small penalties
// for turning, colliding and brushing walls, and takes the best primitive's first action.
// After 16 alternating left/right actions it commits to a whole primitive.
#pragma once

#include <deque>
#include <vector>

#include "sim/ground_truth.h"
#include "sim/motion.h"

namespace unscene {

class GeodesicFollower {
 public:
  explicit GeodesicFollower(const GroundTruth& truth, MotionSettings motion = {});

  double goal_radius() const { return 0.75 * motion_.forward_step; }
  void reset();
  // The next action towards `goal` from `pose`; STOP once within the goal radius.
  Action next(const Pose& pose, const Vec3& goal);

 private:
  const GroundTruth& truth_;
  MotionSettings motion_;
  std::deque<Action> committed_;
  std::vector<Action> history_;
};

}  // namespace unscene
