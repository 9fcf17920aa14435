// Mappers: each step, the belief maps of the five room types around the agent
// (agent/belief_maps.h). The learned seq2seq mapper is in agent/learned.h; the
// ground-truth mapper (the paper's "GT maps" oracle) reads the true crops.
#pragma once

#include "agent/belief_maps.h"
#include "sim/ground_truth.h"
#include "sim/observation.h"

namespace unscene {

class Mapper {
 public:
  virtual ~Mapper() = default;
  virtual void reset() = 0;
  // The maps after this observation (which carries the previous action).
  virtual BeliefMaps update(const Observation& observation) = 0;
};

// Class crops (kNumTargetTypes of cells x cells, classes 0..2) as one-hot belief maps.
BeliefMaps one_hot_beliefs(const std::array<std::vector<uint8_t>, kNumTargetTypes>& crops,
                           int cells);

class GroundTruthMapper : public Mapper {
 public:
  explicit GroundTruthMapper(const GroundTruth& truth) : truth_(truth) {}
  void reset() override {}
  BeliefMaps update(const Observation&) override {
    return one_hot_beliefs(truth_.ego_crops(truth_.pose()), EgoCropSettings{}.cells);
  }

 private:
  const GroundTruth& truth_;
};

}  // namespace unscene
