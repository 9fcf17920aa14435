// Training data for the learned mapper and point predictor: shortest-path trajectories,
// one record per step with what the agent saw (its RGB view, downsampled to the models'
// input size), the previous action, GPS and compass, and the ground truth it is trained
// on (the five egocentric 3-class crops, and P_GT in the episode frame).
//
// On disk (docs/formats.md): DIR/manifest.json and DIR/trajectories.bin.gz, a gzipped
// little-endian stream of episodes (magic "USTRAJ1\n", then per episode its ids, target,
// P_GT and steps; crops packed four cells to a byte).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/episode.h"
#include "sim/house.h"
#include "sim/observation.h"

namespace unscene {

constexpr int kModelImageSize = 64;  // the models' RGB input, pixels a side
constexpr int kCropCells = 64;       // the belief maps' side (26 m crops)

struct TrainingStep {
  std::vector<uint8_t> rgb;  // kModelImageSize^2 x 3
  int previous_action = -1;  // -1 at the first step
  Eigen::Vector2d gps = Eigen::Vector2d::Zero();
  double compass = 0;
  // The five types' crops, kCropCells^2 each, classes 0..2.
  std::array<std::vector<uint8_t>, kNumTargetTypes> crops;
};

struct Trajectory {
  std::string house_id;
  std::string episode_id;
  RoomType target = RoomType::bathroom;
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  // P_GT in the episode frame
  std::vector<TrainingStep> steps;
};

struct TrainingData {
  std::vector<Trajectory> trajectories;
  size_t step_count() const;
};

// The models' RGB input: a box-filtered downsample of an observation's image.
std::vector<uint8_t> model_image(const Observation& observation);

// One episode walked by the shortest-path oracle, recorded as the models see it.
Trajectory record_shortest_path(const House& house, const Episode& episode, Sensors& sensors);

// Writes DIR/trajectories.bin.gz and DIR/manifest.json (with `manifest` merged in) atomically.
void write_training_data(const std::filesystem::path& dir, const TrainingData& data,
                         const std::string& manifest_json);
// Throws Error naming the file for a missing, truncated or malformed data directory.
TrainingData read_training_data(const std::filesystem::path& dir);

}  // namespace unscene
