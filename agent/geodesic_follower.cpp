#include "agent/geodesic_follower.h"

#include <cmath>
#include <limits>

namespace unscene {
namespace {

constexpr int kMaxTurns = 18;          // 180 degrees at 10 degrees a turn
constexpr double kTurnPenalty = 0.02;  // per turn, in units of progress per metre
constexpr double kCollisionPenalty = 0.2;
constexpr double kWallPenalty = 0.05;
constexpr double kWallClearance = 0.05;
constexpr int kOscillation = 16;

}  // namespace

GeodesicFollower::GeodesicFollower(const GroundTruth& truth, MotionSettings motion)
    : truth_(truth), motion_(motion) {}

void GeodesicFollower::reset() {
  committed_.clear();
  history_.clear();
}

Action GeodesicFollower::next(const Pose& pose, const Vec3& goal) {
  const NavMesh& navmesh = truth_.navmesh();
  const double here = navmesh.geodesic_distance(pose.position, goal);
  if (here < goal_radius()) {
    committed_.clear();
    return Action::stop;
  }
  if (!committed_.empty()) {
    const Action a = committed_.front();
    committed_.pop_front();
    history_.push_back(a);
    return a;
  }
  struct Candidate {
    Action turn;
    int turns;
    double score;
  };
  Candidate best{Action::move_forward, 0, -std::numeric_limits<double>::infinity()};
  const double turn = motion_.turn_deg * M_PI / 180.0;
  for (Action direction : {Action::turn_left, Action::turn_right}) {
    for (int n = direction == Action::turn_left ? 0 : 1; n <= kMaxTurns; ++n) {
      Pose trial = pose;
      trial.yaw += (direction == Action::turn_left ? 1 : -1) * n * turn;
      const StepResult step =
          navmesh.try_step(pose.position, pose.position + motion_.forward_step * trial.forward());
      const double there = navmesh.geodesic_distance(step.position, goal);
      double score = (here - there) / motion_.forward_step - kTurnPenalty * n;
      if (step.collided) score -= kCollisionPenalty;
      if (navmesh.distance_to_obstacle(step.position, 0.2) < kWallClearance) score -= kWallPenalty;
      if (score > best.score) best = {direction, n, score};
    }
  }
  const Action first = best.turns == 0 ? Action::move_forward : best.turn;
  // Dithering between left and right: commit to the whole primitive.
  bool alternating = history_.size() >= kOscillation;
  for (size_t i = history_.size() - std::min<size_t>(history_.size(), kOscillation);
       alternating && i + 1 < history_.size(); ++i)
    alternating = (history_[i] == Action::turn_left && history_[i + 1] == Action::turn_right) ||
                  (history_[i] == Action::turn_right && history_[i + 1] == Action::turn_left);
  if (alternating && best.turns > 0) {
    for (int i = 1; i < best.turns; ++i) committed_.push_back(best.turn);
    committed_.push_back(Action::move_forward);
  }
  history_.push_back(first);
  return first;
}

}  // namespace unscene
