// Training data for the learned mapper and point predictor: shortest-path trajectories,
// one record per step with what the agent saw (its RGB view, downsampled to the models'
// input size), the previous action, GPS and compass, and the ground truth it is trained
// on (the five egocentric 3-class crops, P_GT and the aim point in the episode frame), and,
// when a mapper rode along, the belief maps of the target type it gave at each step (what a
// point predictor for that mapper learns from; the anticipation mapper needs depth, which
// the records do not keep, beyond the one view's projection the paper's aligned mapper
// reads).
//
// On disk (docs/formats.md): DIR/manifest.json and DIR/trajectories.bin.gz, a gzipped
// little-endian stream of episodes (magic "USTRAJ3\n", whether maps are recorded, then per
// episode its ids, target, P_GT, aim point and steps; crops and the view's geometry packed
// four cells to a byte, and its colours). Data without them is written and read as format 2.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sim/episode.h"
#include "sim/gzip.h"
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
  // This view projected with its depth into the crop (agent/evidence_map.h, project_view):
  // kCropCells^2 cells, 0 unseen, 1 floor, 2 obstacle, and 6 x kCropCells^2 mean colours of
  // their floor and obstacle points; both empty in data of format 2.
  std::vector<uint8_t> geometry;
  std::vector<uint8_t> colour;
  // The mapper's belief maps of the target type, 3 x kCropCells^2 probabilities scaled to
  // 0..255; empty when no mapper rode along.
  std::vector<uint8_t> maps;
  // P_GT and the aim point in the episode frame as seen from this step: where the nearest
  // room of the type is from here, recorded when an agent drove (`train collect --agent`),
  // which may leave the shortest path and come nearer to another room of the type. Without
  // them a step has its trajectory's (on the shortest path the nearest room stays the one
  // nearest the start).
  std::optional<Eigen::Vector2d> goal, aim;
};

struct Trajectory {
  std::string house_id;
  std::string episode_id;
  RoomType target = RoomType::bathroom;
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  // P_GT in the episode frame
  Eigen::Vector2d aim = Eigen::Vector2d::Zero();   // the aim point (P_GT 0.5 m inside)
  std::vector<TrainingStep> steps;
  Eigen::Vector2d goal_at(const TrainingStep& s) const { return s.goal.value_or(goal); }
  Eigen::Vector2d aim_at(const TrainingStep& s) const { return s.aim.value_or(aim); }
};

// What every step of a data set carries beyond its view, action, pose and crops.
struct TrainingFlags {
  bool has_maps = false;         // `maps`
  bool has_geometry = false;     // `geometry` and `colour` (format 3)
  bool has_step_points = false;  // steps are written with their points (format 4, with geometry)
};

struct TrainingData : TrainingFlags {
  std::vector<Trajectory> trajectories;
  size_t step_count() const;
};

class Mapper;
struct AgentOptions;

// The models' RGB input: a box-filtered downsample of an observation's image.
std::vector<uint8_t> model_image(const Observation& observation);
// The depth view at the same size (the mean of each block), as 0..255 of the normalised
// depth: the anticipation segmenter's fourth input channel.
std::vector<uint8_t> model_depth(const Observation& observation);

// One episode walked by the shortest-path oracle, recorded as the models see it; with a
// `mapper`, also the target type's belief maps it gives at every step.
Trajectory record_shortest_path(const House& house, const Episode& episode, Sensors& sensors,
                                Mapper* mapper = nullptr);

// One episode walked by an agent preset (`train collect --agent`; `seed` as `unscene run`
// seeds the episode), recorded as the models see it, each step with the P_GT and aim point
// of where it stands (sim/episode_generator.h, TargetLocator) and, with `record_maps`, the
// agent's own belief maps of the target type it acted on.
Trajectory record_agent_episode(const House& house, const Episode& episode, Sensors& sensors,
                                const AgentOptions& options, uint64_t seed, bool record_maps);

// Writes a data set a trajectory at a time, so that a collection need not hold it whole:
// DIR/trajectories.bin.gz under a temporary name until finish(), which renames it and then
// writes DIR/manifest.json (a directory with a manifest is complete). A writer destroyed
// before finish() removes its temporary file, and DIR too if it made DIR and DIR is empty;
// what DIR held before stays. Throws Error naming the file.
class TrainingDataWriter {
 public:
  TrainingDataWriter(const std::filesystem::path& dir, TrainingFlags flags, size_t trajectories);
  ~TrainingDataWriter();
  TrainingDataWriter(const TrainingDataWriter&) = delete;
  TrainingDataWriter& operator=(const TrainingDataWriter&) = delete;

  void add(const Trajectory& trajectory);
  // Throws when fewer trajectories were added than the constructor was told.
  void finish(const std::string& manifest_json);
  size_t steps() const { return steps_; }

 private:
  std::filesystem::path dir_;
  bool made_dir_ = false;
  TrainingFlags flags_;
  size_t expected_, added_ = 0, steps_ = 0;
  std::optional<GzipFileWriter> file_;
};

// Writes DIR/trajectories.bin.gz and DIR/manifest.json atomically (a TrainingDataWriter).
void write_training_data(const std::filesystem::path& dir, const TrainingData& data,
                         const std::string& manifest_json);
// Throws Error naming the file for a missing, truncated or malformed data directory.
TrainingData read_training_data(const std::filesystem::path& dir);

}  // namespace unscene
