// The paper's agent (section 4): a mapper's belief maps every step, a point predicted
// from them every `every` steps (k = 6) until `freeze_after` steps (K = 60), after which
// the point is fixed, and a point navigator that walks to it and calls STOP there.
// Without a mapper the predictor gets no maps (the paper's point-prediction baseline).
#pragma once

#include <memory>

#include "agent/agent.h"
#include "agent/mapper.h"
#include "agent/navigator.h"
#include "agent/point_predictor.h"

namespace unscene {

struct PointSchedule {
  int every = 6;
  int freeze_after = 60;
};

class RoomNavAgent : public Agent {
 public:
  RoomNavAgent(std::unique_ptr<Mapper> mapper, std::unique_ptr<PointPredictor> predictor,
               std::unique_ptr<Navigator> navigator, PointSchedule schedule = {})
      : mapper_(std::move(mapper)),
        predictor_(std::move(predictor)),
        navigator_(std::move(navigator)),
        schedule_(schedule) {}

  void reset(const Observation&) override {
    if (mapper_) mapper_->reset();
    navigator_->reset();
    point_.reset();
    beliefs_.reset();
  }
  Action act(const Observation& o) override {
    if (mapper_) beliefs_ = mapper_->update(o);
    const bool due = o.step % schedule_.every == 0 && o.step < schedule_.freeze_after;
    if (!point_ || due) point_ = predictor_->predict(o, beliefs_ ? &*beliefs_ : nullptr);
    return navigator_->act(o, *point_);
  }
  AgentDebug debug() const override {
    AgentDebug d;
    d.predicted_point = point_;
    d.beliefs = beliefs_;
    navigator_->describe(d);
    return d;
  }

 private:
  std::unique_ptr<Mapper> mapper_;
  std::unique_ptr<PointPredictor> predictor_;
  std::unique_ptr<Navigator> navigator_;
  PointSchedule schedule_;
  std::optional<Eigen::Vector2d> point_;
  std::optional<BeliefMaps> beliefs_;
};

}  // namespace unscene
