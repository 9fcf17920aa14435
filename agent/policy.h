// Learned navigation policies (the paper's section 4.3): a recurrent actor-critic that maps
// each step's inputs to a distribution over the four actions and a value. The point-goal
// policy (`--nav policy`) sees depth, the goal vector and its previous action; the
// room-navigation policies see the target type instead of a goal, depth, and the RGB view
// (vanilla-policy) or the target type's belief maps (mapgen+policy, gtmaps+policy).
// agent/ppo.h trains them; this header is all the rest of the project needs to run them.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "agent/agent.h"
#include "agent/mapper.h"
#include "agent/navigator.h"

namespace unscene {

// The inputs a policy model takes, from its file's config.
struct PolicyInputs {
  std::string task;  // "pointnav" (a goal vector) or "roomnav" (the target type)
  bool rgb = false;
  bool maps = false;                                   // the target type's three belief-map classes
  int width = 0, feature = 0, hidden = 0, layers = 0;  // the net's sizes (agent/policy_net.h)
};

// Throws Error naming the file unless it holds a policy model for `task` (any if empty).
PolicyInputs check_policy_model(const std::string& path, const std::string& task = "");

// How a policy picks its action: its likeliest (PolicyActing{}'s), or drawn from its
// distribution, seeded (`sample`, as PPO trains it and habitat-baselines evaluates: the
// presets' default, AgentOptions::policy_sample). Which does better depends on the policy
// (docs/results.md, "The learned navigation policies").
struct PolicyActing {
  bool sample = false;
  uint64_t seed = 1;
};

// The point navigator of `--nav policy`: acts on its depth, the goal in its own frame and
// its previous action.
class PolicyNavigator : public Navigator {
 public:
  explicit PolicyNavigator(const std::string& model_path, const PolicyActing& acting = {});
  ~PolicyNavigator() override;
  void reset() override;
  Action act(const Observation& observation, const Eigen::Vector2d& goal) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A room-navigation policy as a whole agent: the target type and the views in, actions out;
// `mapper` (or none) gives it maps when its model takes them.
class PolicyAgent : public Agent {
 public:
  PolicyAgent(const std::string& model_path, std::unique_ptr<Mapper> mapper,
              const PolicyActing& acting = {});
  ~PolicyAgent() override;
  void reset(const Observation& first) override;
  Action act(const Observation& observation) override;
  AgentDebug debug() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unscene
