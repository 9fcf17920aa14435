#include "sim/ground_truth.h"

#include "sim/episode_generator.h"

namespace unscene {
namespace {

DistanceField target_region_field(const House& house, const Episode& episode) {
  std::vector<int> sources;
  const auto cells = room_cells(house);
  for (size_t r = 0; r < cells.size(); ++r) {
    if (house.plan().rooms[r].type != episode.target) continue;
    for (size_t i = 0; i < cells[r].cells.size(); ++i)
      if (cells[r].margin[i] >= kSuccessMargin) sources.push_back(cells[r].cells[i]);
  }
  return DistanceField::from_cells(house.grid, sources);
}

}  // namespace

GroundTruth::GroundTruth(const House& house, const Episode& episode, const Pose& pose)
    : house_(&house),
      episode_(&episode),
      pose_(&pose),
      target_field_(target_region_field(house, episode)) {}

bool GroundTruth::in_target_region(const Vec3& p) const {
  return house_->scene.in_room_of_type(p, episode_->target, kSuccessMargin);
}

double GroundTruth::distance_to_target(const Vec3& p) const {
  if (in_target_region(p)) return 0;
  return target_field_.at(p);
}

std::array<std::vector<uint8_t>, kNumTargetTypes> GroundTruth::ego_crops(
    const Pose& pose, const EgoCropSettings& settings) const {
  return unscene::ego_crops(house_->topdown, pose, settings);
}

}  // namespace unscene
