// Training the mapper and the point predictor on shortest-path trajectories
// (agent/dataset.h): Adam, seeded, a checkpoint after every epoch that a rerun with
// `resume` continues from, and per-epoch loss and validation metrics handed to the caller.
#pragma once

#include <array>
#include <functional>
#include <string>

#include "agent/dataset.h"

namespace unscene {

// The paper's map metrics (Table 2): mean IoU over the three classes and per-class pixel
// accuracy (recall), over every cell of every type's crop at every step; percentages.
struct MapMetrics {
  double miou = 0;
  std::array<double, 3> class_accuracy{};
  std::array<double, 3> class_iou{};  // class 2 ("room of type r") is the paper's class 3
  double mean_accuracy = 0;
  size_t cells = 0;
  // The stop check's question (agent/room_nav_agent.h), asked of every type at every sample:
  // do the maps give the room class 0.5 or more on average over the four cells under the
  // agent, against whether most of those cells truly are the room class. Percent; negative
  // where not measured (mappers other than the anticipation mapper).
  double here_precision = -1;
  double here_recall = -1;
};

// Counts of that question's answers, and their precision and recall into `m`.
struct RoomHereCounts {
  double true_positive = 0, false_positive = 0, false_negative = 0;
  void into(MapMetrics& m) const;
};

// The metrics of a confusion matrix of counts [truth][prediction].
using MapConfusion = std::array<std::array<double, 3>, 3>;
MapMetrics map_metrics(const MapConfusion& confusion);

// Point error: mean distance between predicted and true P_GT, metres, and the same
// relative to the distance from the agent to P_GT (at least 1 m), percent.
struct PointMetrics {
  double error_m = 0;
  double relative_error = 0;
  size_t samples = 0;
};

struct EpochReport {
  int epoch = 0;  // 1-based
  int epochs = 0;
  double train_loss = 0;
  double val_loss = 0;
  double samples_per_second = 0;
  double seconds = 0;
  MapMetrics map;            // mapper training
  PointMetrics point;        // point training, by the decoding the saved model uses
  std::string point_decode;  // that decoding, one of nets::kPointDecodings
  // Every decoding of the heatmap, in nets::kPointDecodings' order.
  std::vector<std::pair<std::string, PointMetrics>> point_by_decode;
  int best_epoch = 0;  // point training: the epoch, so far, whose weights the model file holds
};

struct TrainHooks {
  std::function<void(size_t done, size_t total)> progress;  // samples within the epoch
  std::function<void(const EpochReport&)> epoch_done;
};

struct TrainSettings {
  std::string out;  // the model file; OUT.ckpt is its checkpoint
  int epochs = 10;
  uint64_t seed = 1;
  double learning_rate = 5e-4;
  int batch = 8;  // episodes (mapper) or steps (point)
  bool resume = false;
  int threads = 2;
};

struct MapperTrainSettings : TrainSettings {
  std::string variant = "lstm";  // lstm, lstm-nomaps, cnn
  int width = 16;
  int feature = 256;
  int fuse = 512;
  int hidden = 256;
  double teacher_forcing = 0.5;  // probability of the ground-truth previous map
  bool prior_init = true;        // start the cell prior at the crops' log class frequencies
  // The aligned path (nets::MapperConfig::aligned); needs data of format 3.
  bool aligned = false;
  // Truncated backpropagation through time: an update every `window` steps of a batch's
  // episodes (0: one per batch, through whole episodes).
  int window = 0;
};

struct PointTrainSettings : TrainSettings {
  // One LibTorch thread: on the 2-core development machine two made updates 12x slower.
  PointTrainSettings() { threads = 1; }
  // The maps it learns from: predicted (by `mapper`, run over the data), recorded (the maps
  // the data's collection recorded from its mapper: `train collect --mapper`), gt or none.
  std::string maps = "predicted";
  std::string mapper;  // the mapper model that predicts them, for "predicted"
  // The point it learns to predict: "aim", the aim point (P_GT moved 0.5 m into its room,
  // where stopping succeeds), or "goal", P_GT itself (the paper's label, on the room's edge).
  std::string label = "aim";
  int width = 32;  // channels of the heatmap's convolutions
  // Image features broadcast to every cell; 0: no image; -1: none with ground-truth maps
  // (the view adds little to true maps, and overfits), else 8.
  int image_features = -1;
  int resolved_image_features() const {
    return image_features >= 0 ? image_features : maps == "gt" ? 0 : 8;
  }
  // How the saved model turns its heatmap into a point: one of nets::kPointDecodings, or
  // "auto", the one with the lowest relative error on the validation data at each epoch.
  std::string decode = "auto";
  bool mirror = true;  // flip half of each batch left-right (maps, image and point)
  // The loss's L1 term in units of the distance to P_GT (at least 1 m), as the relative
  // error weighs each step, instead of half a crop: the steps near P_GT weigh up to 13 times
  // more.
  bool relative_loss = false;
  // A wall-time budget (0: none): no epoch starts that, as long as the last, would end past
  // it. The report's `epoch` says how many ran.
  double max_minutes = 0;
};

// Return the last epoch's report; train_point's validation metrics are those of the model
// file it wrote, the best epoch's (EpochReport::best_epoch). Throw Error for bad settings
// or data.
EpochReport train_mapper(const TrainingData& train, const TrainingData& val,
                         const MapperTrainSettings& settings, const TrainHooks& hooks = {});
EpochReport train_point(const TrainingData& train, const TrainingData& val,
                        const PointTrainSettings& settings, const TrainHooks& hooks = {});

// A mapper model's metrics on `data`, running it as at inference (random map at t = 0,
// then its own predictions); `seed` draws the random maps.
MapMetrics evaluate_mapper(const std::string& model, const TrainingData& data, uint64_t seed = 1);
// The no-learning point baseline: the centre of the target-type cell of the ground-truth
// crop nearest to the agent (the agent's own position where the crop holds none), scored
// against P_GT like the point predictor.
PointMetrics evaluate_nearest_cell_rule(const TrainingData& val);
// The rule for recorded (predicted) maps: the nearest cell the maps give even odds or
// better of being the target type, else their likeliest cell.
PointMetrics evaluate_belief_rule(const TrainingData& val);
// The prior that needs no learning: for each target type, the mean point `label` ("aim" or
// "goal") of the training steps in the agent's frame, scored against P_GT.
PointMetrics evaluate_point_prior(const TrainingData& train, const TrainingData& val,
                                  const std::string& label);
// The per-class frequency prior: at every crop cell and type, the class most frequent there
// in `train`, scored on `val`.
MapMetrics evaluate_frequency_prior(const TrainingData& train, const TrainingData& val);

}  // namespace unscene
