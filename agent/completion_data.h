// Training data for the anticipation mapper's completion net, made without rendering (as
// PONI does): a generated house's top-down maps are "seen" along shortest-path
// trajectories between random navigable points, by rays fanned over the camera's field of
// view on the floor plan, stopped by walls and furniture, and written into an EvidenceMap
// with the room-type evidence a perfect labeller would give, corrupted by perception noise
// (whole rooms mislabelled, single points flipped). Each sample is the egocentric evidence
// crop at one step and the five true class crops at that pose.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "agent/evidence_map.h"
#include "sim/house.h"
#include "sim/random.h"

namespace unscene {

struct CompletionSample {
  std::vector<uint8_t> input;                               // kEvidenceChannels x 64 x 64, 0..255
  std::array<std::vector<uint8_t>, kNumTargetTypes> crops;  // classes 0..2, 64 x 64 each
};

struct SyntheticViewSettings {
  int trajectories_per_house = 4;
  int samples_per_trajectory = 6;
  double range_m = 9.85;      // the depth sensor's usable range
  double min_ahead_m = 1.25;  // floor closer ahead than this is below the camera's view
  double hfov_deg = 90;
  double ray_spacing_m = 0.2;  // neighbouring rays this far apart at full range
  // Perception noise. Without a confusion matrix: the probability that a room's evidence
  // is another class, and that one point's evidence is a random class. With one (the
  // segmentation net's measured P(predicted | true), kEvidenceClasses rows), each room's
  // evidence is drawn from its true class's row once per trajectory, and each point's
  // afresh with probability point_noise, so errors are correlated within a room as a
  // real labeller's are.
  double room_mislabel = 0.1;
  double point_noise = 0.1;
  std::vector<std::vector<double>> confusion;
  double min_path_m = 3;
};

// Appends trajectories_per_house x samples_per_trajectory samples from one house.
void synthesize_completion_samples(const House& house, const SyntheticViewSettings& settings,
                                   Rng& rng, std::vector<CompletionSample>& out);

// The poses of one synthetic walk along a path: turns of 10 degrees towards each segment,
// then steps of 0.25 m (Habitat's action sizes), starting at `start_yaw`.
std::vector<Pose> walk_along(const std::vector<Vec3>& path, double start_yaw);

// What the camera at `pose` sees of the house, written into `map` (episode frame of
// `start`). `room_class` maps a room index to its evidence class for this trajectory.
void observe_topdown(const House& house, const Pose& pose, const Pose& start,
                     const std::vector<int>& room_class, const SyntheticViewSettings& settings,
                     Rng& rng, EvidenceMap& map);

}  // namespace unscene
