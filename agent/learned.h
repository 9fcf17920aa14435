// The learned mapper (f_map) and point predictor (f_point) behind the agent interfaces.
// Model files are loaded once per process and shared, read-only, by every episode and
// thread; each agent runs its inference on the calling thread alone.
#pragma once

#include <memory>
#include <string>

#include "agent/mapper.h"
#include "agent/point_predictor.h"

namespace unscene {

class LearnedMapper : public Mapper {
 public:
  // `seed` draws the random input map of the first step (the paper's inference).
  LearnedMapper(const std::string& model_path, uint64_t seed);
  ~LearnedMapper() override;
  void reset() override;
  BeliefMaps update(const Observation& observation) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class LearnedPointPredictor : public PointPredictor {
 public:
  explicit LearnedPointPredictor(const std::string& model_path);
  ~LearnedPointPredictor() override;
  Eigen::Vector2d predict(const Observation& observation, const BeliefMaps* beliefs) override;
  bool uses_maps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Loads a model file as `kind` ("mapper" or "point"); throws Error naming the file.
void check_model_file(const std::string& path, const std::string& kind);
// Whether a point model file takes maps.
bool point_model_uses_maps(const std::string& path);

}  // namespace unscene
