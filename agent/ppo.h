// Training the navigation policies (agent/policy.h): PPO with GAE (Schulman et al.), the
// paper's settings (rollouts of 128 steps from several environments, 2 epochs of 2
// minibatches, Adam 2.5e-4, gamma 0.99, tau 0.95) and reward (2.5 on success, minus the
// change in geodesic distance, minus 0.01 a step); optionally warm-started by imitation of
// the shortest-path follower (behaviour cloning, then DAgger rounds that hand the wheel to
// the policy a growing share of the steps); and DD-PPO (Wijmans et al., 2020): worker
// processes whose gradients are averaged every minibatch (agent/distributed.h), with the
// preemption of stragglers. The environments of a worker are stepped on its own threads.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sim/episode.h"
#include "sim/house.h"
#include "sim/observation.h"

namespace unscene {

struct PolicyTrainSettings {
  std::string out;  // the model file; OUT.ckpt is its checkpoint
  // pointnav: reach the episode's aim point (success: STOP within 0.2 m, Habitat's); roomnav:
  // reach the target room (success: STOP inside it, the episode's own metric).
  std::string task = "pointnav";
  bool rgb = false;           // the RGB view beside depth
  std::string maps = "none";  // roomnav: none, predicted (by `mapper`) or gt
  std::string mapper;         // the mapper model for maps = predicted
  // pointnav, fine-tuning (the paper's "+ Fine-tune"): the goal is the point this RoomNav
  // preset predicts along the episode (agent/presets.h's make_point_tracker), and reward and
  // success are the room's (the target room's distance; STOP inside it).
  std::string finetune_on;
  int width = 16, feature = 256, hidden = 256, layers = 2;  // agent/policy_net.h

  int envs = 8;  // environments per worker
  int rollout = 128;
  int ppo_epochs = 2;
  int minibatches = 2;
  double learning_rate = 2.5e-4;
  double gamma = 0.99, tau = 0.95;
  double clip = 0.2;
  double value_coef = 0.5, entropy_coef = 0.01;
  double max_grad_norm = 0.5;
  // PPO's learning rate and clip range fall linearly to zero over the budget (the larger share
  // spent, of its frames or of its minutes), as habitat-baselines' PPO does with
  // use_linear_lr_decay and use_linear_clip_decay; imitation keeps its own rate.
  bool linear_decay = false;
  double success_reward = 2.5, slack_reward = 0.01;
  int max_steps = 500;  // the episode's step limit

  int64_t frames = 1'000'000;  // the budget, over every worker
  double max_minutes = 0;      // and a wall-time budget (0: none)
  // Imitation first: this many frames of behaviour cloning and DAgger, in `dagger_rounds`
  // + 1 equal stages in which the expert drives an episode with probability 1, 1/2, 1/4,
  // ..., labelling every step (the policy's own episodes measure it). The policy drives its
  // episodes greedily then, as at inference; PPO samples its actions.
  int64_t imitation_frames = 0;
  int dagger_rounds = 3;
  // In the DAgger rounds the expert takes over a policy's episode that has come no nearer
  // its goal in this many steps (0: never), so that the steps of an episode the policy has
  // lost (turning in place, pushing at a wall) fill no more of a rollout than this; the
  // policy's episode counts as a failure.
  int dagger_patience = 40;
  // Imitation learns from labels, not from a noisy advantage: more passes over each rollout
  // at a larger step than PPO's.
  int imitation_epochs = 4;
  double imitation_learning_rate = 1e-3;

  int env_threads = 1;  // threads stepping this worker's environments
  // DD-PPO: once this share of the workers has its whole rollout, the others stop theirs,
  // provided they hold at least `min_rollout_share` of it.
  double preempt_share = 0.6, min_rollout_share = 0.25;
  uint64_t seed = 1;
  bool resume = false;
  int checkpoint_every = 10;  // updates
  std::string init;           // a policy model file to start from (fine-tuning)
};

// One update, summed over the workers.
struct PolicyUpdateReport {
  int64_t update = 0;
  int64_t frames = 0;            // so far, resumed runs' included
  int64_t resumed_frames = 0;    // the checkpoint's, where a --resume began (0: a fresh run)
  double seconds = 0;            // so far
  double frames_per_second = 0;  // of this update
  std::string phase;             // "imitation" or "ppo"
  double expert_share = 0;       // the probability the expert drove an episode this update
  // Imitation: the share of steps whose likeliest action is the expert's, and the share of
  // its commonest action (what a policy that ignores its inputs would agree on).
  double expert_agreement = 0, expert_majority = 0;
  double reward = 0;  // mean reward a step
  int episodes = 0;   // the policy's that ended this update, the ones taken over included
  int takeovers = 0;  // DAgger: the policy's episodes the expert took over (failures)
  // Over the latest episodes the policy drove (at least 100, or all there are).
  double success = 0, spl = 0;
  int window_episodes = 0;
  double policy_loss = 0, value_loss = 0, entropy = 0, imitation_loss = 0;
  double learning_rate = 0;  // this update's
  int workers = 1;
  double rollout_share = 1;  // of the rollout steps collected, over the workers (preemption)
};

struct PolicyTrainHooks {
  std::function<void(const PolicyUpdateReport&)> update_done;  // rank 0 only
};

// The sensors of one environment in a house (render/ makes them; agent/ does not depend on it).
using SensorFactory = std::function<std::unique_ptr<Sensors>(const House&)>;

// Trains on `episodes` (drawn at random, seeded) of `houses`; returns the last update's
// report (a resumed run that had finished its budget trains nothing: its report has no
// phase). Inside a DD-PPO world (agent/distributed.h's world_from_environment) only rank 0
// writes files and calls hooks. Throws Error for bad settings.
PolicyUpdateReport train_policy(const HouseSet& houses, const std::vector<Episode>& episodes,
                                const SensorFactory& make_sensors,
                                const PolicyTrainSettings& settings,
                                const PolicyTrainHooks& hooks = {});

}  // namespace unscene
