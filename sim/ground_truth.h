// The one door through which oracle agents see the true state of an episode: the agent's
// pose, P_GT and the aim point, whether a point is inside the target region, geodesic
// distances and paths, and the navmesh to simulate motion primitives on. Learned and
// classical agents are never given one.
#pragma once

#include <array>

#include "sim/distance_field.h"
#include "sim/episode.h"
#include "sim/house.h"
#include "sim/motion.h"

namespace unscene {

class GroundTruth {
 public:
  GroundTruth(const House& house, const Episode& episode, const Pose& pose);

  const Pose& pose() const { return *pose_; }
  const Episode& episode() const { return *episode_; }
  const Vec3& goal_position() const { return episode_->goal_position(); }
  const Vec3& aim_position() const { return episode_->aim_position; }
  const NavMesh& navmesh() const { return house_->navmesh; }
  const Scene& scene() const { return house_->scene; }

  // Inside a room of the target type by at least the success margin.
  bool in_target_region(const Vec3& p) const;
  // Geodesic distance from p to the nearest point of the target region (0 inside it).
  double distance_to_target(const Vec3& p) const;
  double geodesic_distance(const Vec3& a, const Vec3& b) const {
    return house_->navmesh.geodesic_distance(a, b);
  }
  ShortestPath shortest_path(const Vec3& a, const Vec3& b) const {
    return house_->navmesh.shortest_path(a, b);
  }
  // The ground-truth egocentric crops of the five types' 3-class maps at `pose`
  // (sim/topdown.h).
  std::array<std::vector<uint8_t>, kNumTargetTypes> ego_crops(
      const Pose& pose, const EgoCropSettings& settings = {}) const;

 private:
  friend class Env;
  const House* house_;
  const Episode* episode_;
  const Pose* pose_;  // the live pose of the Env that owns this
  DistanceField target_field_;
};

}  // namespace unscene
