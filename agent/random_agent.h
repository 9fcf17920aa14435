// The paper's random baseline: uniform among MOVE_FORWARD, TURN_LEFT and TURN_RIGHT, then
// STOP after a fixed number of actions (60).
#pragma once

#include "agent/agent.h"
#include "sim/random.h"

namespace unscene {

class RandomAgent : public Agent {
 public:
  RandomAgent(uint64_t seed, int actions_before_stop = 60)
      : rng_(seed), budget_(actions_before_stop) {}
  void reset(const Observation&) override { taken_ = 0; }
  Action act(const Observation&) override {
    if (taken_++ >= budget_) return Action::stop;
    constexpr Action kChoices[] = {Action::move_forward, Action::turn_left, Action::turn_right};
    return kChoices[rng_.uniform_int(0, 2)];
  }

 private:
  Rng rng_;
  int budget_;
  int taken_ = 0;
};

}  // namespace unscene
