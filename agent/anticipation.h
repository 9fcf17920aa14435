// The anticipation mapper: the project's own mapper beside the paper's seq2seq, in the
// design later work converged on (Occupancy Anticipation, ECCV 2020; PONI, CVPR 2022).
//  - Perception: a small fully convolutional net labels every pixel of the RGB view with
//    a room-type evidence class (agent/evidence_map.h), trained on labels the renderer
//    gives for free (the room under each depth pixel); depth places every pixel.
//  - Memory, without learning: an EvidenceMap registered by GPS and compass.
//  - Completion: a U-Net from the egocentric evidence crop to the 5 x 3 amodal belief
//    maps, trained without rendering on partial maps of generated houses
//    (agent/completion_data.h).
// One model file holds both nets (kind "anticipation"); `train completion --segmenter`
// writes it. LibTorch stays inside agent/.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agent/completion_data.h"
#include "agent/mapper.h"
#include "agent/training.h"

namespace unscene {

class AnticipationMapper : public Mapper {
 public:
  explicit AnticipationMapper(const std::string& model_path);
  ~AnticipationMapper() override;
  void reset() override;
  BeliefMaps update(const Observation& observation) override;
  // The evidence crop the last update completed (kEvidenceChannels x 64 x 64).
  const std::vector<float>& last_input() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Throws Error naming the file unless it loads as an anticipation model.
void check_anticipation_model(const std::string& path);
// Whether a file is an anticipation model (and not another mapper); throws for bad files.
bool is_anticipation_model(const std::string& path);

// --- Perception: per-pixel room-type evidence -----------------------------------------

// One rendered view as the segmentation net sees it: the models' 64 x 64 RGB input, the
// depth at the same size, and the evidence class of every pixel.
struct SegmentationSample {
  std::vector<uint8_t> rgb;     // 64 x 64 x 3
  std::vector<uint8_t> depth;   // 64 x 64, normalised depth x 255 (model_depth)
  std::vector<uint8_t> labels;  // 64 x 64, kEvidenceClasses classes
};

// The true evidence class of each of the labels_size^2 pixels of an observation: the room
// under the depth point at the pixel's centre (moved 0.1 m back towards the camera, so that
// a wall counts for the room it faces), no room where the ray hits nothing.
std::vector<uint8_t> true_evidence_labels(const House& house, const Pose& pose,
                                          const Observation& observation, int labels_size = 64);

// Every `every`-th step of the shortest-path walk of one episode, with true labels.
std::vector<SegmentationSample> record_segmentation(const House& house, const Episode& episode,
                                                    Sensors& sensors, int every = 2);

struct SegmentationMetrics {
  double pixel_accuracy = 0;                   // percent
  double mean_iou = 0;                         // over the evidence classes present, percent
  std::vector<std::vector<double>> confusion;  // pixel counts [true][predicted]
};

// The validation confusion a segmentation model file records, as rows of P(predicted |
// true): the perception noise the completion net is trained with.
std::vector<std::vector<double>> segmentation_confusion(const std::string& path);

struct SegmentationTrainSettings : TrainSettings {
  int width = 24;
  bool context = true;  // the image-wide context layer (SegNet); files without it load too
  bool mirror = true;   // mirror half the training views (labels with them)
  bool depth = true;    // depth as a fourth input channel; files without it read RGB only
};

// Returns the final val metrics; `report.map.miou` holds the segmentation mean IoU too.
SegmentationMetrics train_segmentation(const std::vector<SegmentationSample>& train,
                                       const std::vector<SegmentationSample>& val,
                                       const SegmentationTrainSettings& settings,
                                       const TrainHooks& hooks = {});
// The majority class of the training pixels, scored on `val` (the no-learning baseline).
SegmentationMetrics evaluate_segmentation_prior(const std::vector<SegmentationSample>& train,
                                                const std::vector<SegmentationSample>& val);

// --- Completion -----------------------------------------------------------------------

struct CompletionTrainSettings : TrainSettings {
  int width = 16;
  std::string segmenter;   // a segmentation model file, bundled into the output
  double room_weight = 2;  // the loss weight of class 2 (the rare "room of type r")
  // Fine-tuning: an anticipation model whose completion net (and segmenter, unless
  // `segmenter` is given) the training starts from; its width is kept.
  std::string init;
};

// Every `every`-th step of the shortest-path walk of one episode as the anticipation
// mapper of `model` sees it: its own segmenter's labels projected with depth into the
// evidence map, the crop, and the true crops at that pose (fine-tuning data for the
// completion net, on rendered views).
std::vector<CompletionSample> record_completion_samples(const House& house, const Episode& episode,
                                                        Sensors& sensors, const std::string& model,
                                                        int every = 3);

// Writes to `out` the anticipation model `model` with its segmenter replaced by the one in
// the segmentation model file `segmenter` (a better perception net under a trained
// completion net, before fine-tuning the two together on what the new one sees).
void replace_segmenter(const std::string& model, const std::string& segmenter,
                       const std::string& out);

EpochReport train_completion(const std::vector<CompletionSample>& train,
                             const std::vector<CompletionSample>& val,
                             const CompletionTrainSettings& settings, const TrainHooks& hooks = {});
// An anticipation model's completion net on samples.
MapMetrics evaluate_completion(const std::string& model, const std::vector<CompletionSample>& val);
// The reference rows that need no learning (Table 2): the per-cell frequency prior of
// `train`, and the observed-region ceiling: the truth wherever the sample's evidence
// covers a cell, the prior elsewhere.
MapMetrics evaluate_completion_prior(const std::vector<CompletionSample>& train,
                                     const std::vector<CompletionSample>& val);
MapMetrics evaluate_observed_ceiling(const std::vector<CompletionSample>& train,
                                     const std::vector<CompletionSample>& val);

}  // namespace unscene
