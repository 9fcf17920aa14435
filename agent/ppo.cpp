#include "agent/ppo.h"

#include <malloc.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include "agent/distributed.h"
#include "agent/geodesic_follower.h"
#include "agent/mapper.h"
#include "agent/model_file.h"
#include "agent/policy_net.h"
#include "agent/presets.h"
#include "sim/distance_field.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/error.h"
#include "sim/random.h"

namespace unscene {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr double kPointGoalSuccess = 0.2;  // Habitat PointNav's success distance, metres
constexpr double kProgress = 0.1;          // metres nearer the goal that count as progress

void check(const PolicyTrainSettings& s, size_t episodes) {
  if (s.out.empty()) throw UsageError("--out is required");
  if (s.task != "pointnav" && s.task != "roomnav")
    throw UsageError("--task must be pointnav or roomnav, not '" + s.task + "'");
  if (s.maps != "none" && s.maps != "predicted" && s.maps != "gt")
    throw UsageError("maps must be none, predicted or gt, not '" + s.maps + "'");
  if (s.task == "pointnav" && s.maps != "none")
    throw UsageError("a point-goal policy takes no maps");
  if (!s.finetune_on.empty() && s.task != "pointnav")
    throw UsageError("--finetune-on trains a point-goal policy: --task must be pointnav");
  if (!s.finetune_on.empty() && !preset_uses_navigator(s.finetune_on))
    throw UsageError("--finetune-on: " + s.finetune_on +
                     " predicts no point (a RoomNav preset with a navigator is needed)");
  if (s.maps == "predicted" && s.mapper.empty()) throw UsageError("predicted maps need --mapper");
  if (s.envs < 1 || s.rollout < 2 || s.ppo_epochs < 1 || s.imitation_epochs < 1 ||
      !(s.imitation_learning_rate > 0) || s.minibatches < 1 || s.envs % s.minibatches != 0)
    throw UsageError("--envs must be a positive multiple of --minibatches, --rollout at least 2");
  if (s.env_threads < 1) throw UsageError("--env-threads must be at least 1");
  if (s.frames < 1) throw UsageError("--frames must be at least 1");
  if (s.imitation_frames < 0 || s.dagger_rounds < 0 || s.dagger_patience < 0)
    throw UsageError(
        "--imitation-frames, --dagger-rounds and --dagger-patience must not be negative");
  if (!(s.learning_rate > 0)) throw UsageError("--lr must be positive");
  if (!(s.preempt_share > 0 && s.preempt_share <= 1 && s.min_rollout_share > 0 &&
        s.min_rollout_share <= 1))
    throw UsageError("the preemption shares must lie in (0, 1]");
  if (episodes == 0) throw Error("no training episodes");
}

// One environment of a worker, with what its rewards, its expert and its maps need.
struct Slot {
  explicit Slot(uint64_t seed) : rng(seed) {}

  Rng rng;
  const House* house = nullptr;
  std::unique_ptr<Sensors> sensors;
  std::unique_ptr<Env> env;
  std::unique_ptr<GeodesicFollower> expert;
  std::unique_ptr<Mapper> mapper;
  std::unique_ptr<PointTracker> tracker;    // fine-tuning: the preset's predicted points
  std::optional<DistanceField> goal_field;  // pointnav: distances to the aim point
  Observation observation;
  // pointnav: the aim, or the predicted point while fine-tuning (episode frame)
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  std::optional<BeliefMaps> beliefs;
  double distance = 0;         // to the aim point, or to the target region (room_goal())
  double start_distance = 0;   // pointnav: the shortest path's length, for SPL
  double nearest = 0;          // the least distance yet this episode
  int stalled = 0;             // steps since it last came kProgress nearer than nearest
  bool first = true;           // the observation is its episode's first
  bool expert_drives = false;  // imitation: this episode is the expert's

  // What the last step gave.
  float reward = 0;
  bool done = false;
  bool success = false;
  double spl = 0;
};

class Trainer {
 public:
  Trainer(const HouseSet& houses, const std::vector<Episode>& episodes,
          const SensorFactory& make_sensors, const PolicyTrainSettings& s)
      : houses_(houses),
        episodes_(episodes),
        make_sensors_(make_sensors),
        s_(s),
        world_(world_from_environment()),
        group_(world_) {}

  PolicyUpdateReport run(const PolicyTrainHooks& hooks);

 private:
  // Whether the episodes reward reaching the target room (room navigation, and fine-tuning a
  // point-goal policy on predicted points), not the aim point.
  bool room_goal() const { return s_.task == "roomnav" || !s_.finetune_on.empty(); }

  // What this worker's rollout held.
  struct Tally {
    int steps = 0;  // collected: the rollout's, or fewer where a straggler was preempted
    double episodes = 0, successes = 0, spl_sum = 0;  // of the episodes the policy drove
    double takeovers = 0;  // DAgger: the policy's episodes the expert took over
    double agreed = 0;     // imitation: the steps whose likeliest action was the expert's
    std::array<double, policy::kNumActions> labels{};  // imitation: the expert's actions
  };
  // The means over an update's minibatches.
  struct Losses {
    double policy = 0, value = 0, entropy = 0, imitation = 0;
  };

  void start_episode(Slot& slot);
  double distance_now(const Slot& slot) const;
  Action expert_action(Slot& slot) const;
  // DAgger: the expert drives the rest of a policy's episode that has stalled.
  void take_over(Slot& slot) const;
  void step(Slot& slot, Action action);
  void step_all(const std::vector<Action>& actions);

  void set_up();
  void fill_rows(policy::Inputs& in, int64_t first_row) const;
  Tally collect(bool imitating, double expert_share);
  void estimate_advantages(int steps);
  Losses learn(int steps, bool imitating);
  // 1 less the larger share spent, of the frames or of the minutes (1 without --linear-decay).
  double remaining_budget(double seconds) const;
  // This update's Adam step: imitation's, or PPO's scaled by the budget still to spend.
  double learning_rate(bool imitating) const {
    return imitating ? s_.imitation_learning_rate : s_.learning_rate * remaining_;
  }

  const HouseSet& houses_;
  const std::vector<Episode>& episodes_;
  const SensorFactory& make_sensors_;
  PolicyTrainSettings s_;
  WorldInfo world_;
  GradientGroup group_;
  std::vector<std::unique_ptr<Slot>> slots_;

  // Set up by set_up(): the net, its optimizer, and the progress a checkpoint brought.
  policy::Config config_;
  policy::Net net_{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer_;
  int64_t update_ = 0, frames_ = 0;
  double earlier_seconds_ = 0;
  // The share of the budget still to spend, by which --linear-decay scales PPO's learning
  // rate and clip range; every rank holds rank 0's.
  double remaining_ = 1;
  Rng rng_{0};  // who drives an episode while imitating

  // The rollout, [T, E] for T steps of E environments (the inputs' rows step-major), and
  // the recurrent state at its start and at its end.
  policy::Inputs inputs_, next_inputs_;
  torch::Tensor masks_, actions_, expert_, old_log_probs_, values_, rewards_, dones_;
  torch::Tensor returns_, advantages_;  // estimate_advantages(): the advantages normalized
  policy::State state_, rollout_state_;
};

void Trainer::start_episode(Slot& slot) {
  const Episode& episode =
      episodes_[slot.rng.uniform_int(0, static_cast<int>(episodes_.size()) - 1)];
  const House& house = houses_.get(episode.scene_id);
  if (&house != slot.house) {
    slot.env.reset();
    slot.sensors = make_sensors_(house);
    EnvSettings settings;
    settings.max_steps = s_.max_steps;
    slot.env = std::make_unique<Env>(house, slot.sensors.get(), settings);
    slot.house = &house;
  }
  slot.observation = slot.env->reset(episode);
  const GroundTruth& truth = slot.env->ground_truth();
  slot.expert = std::make_unique<GeodesicFollower>(truth);
  if (!s_.finetune_on.empty()) {
    slot.tracker =
        make_point_tracker(AgentOptions(s_.finetune_on, "planner"), truth, slot.rng.next());
    slot.goal = slot.tracker->update(slot.observation);
  } else if (s_.task == "pointnav") {
    slot.goal_field = DistanceField::from_point(house.grid, episode.aim_position);
    slot.goal = EpisodeFrame(episode.start_pose()).from_world(episode.aim_position);
  }
  if (s_.maps == "gt") slot.mapper = std::make_unique<GroundTruthMapper>(truth);
  if (s_.maps == "predicted" && !slot.mapper)
    slot.mapper = make_model_mapper(s_.mapper, slot.rng.next());
  if (slot.mapper) {
    slot.mapper->reset();
    slot.beliefs = slot.mapper->update(slot.observation);
  }
  slot.distance = slot.start_distance = slot.nearest = distance_now(slot);
  slot.stalled = 0;
  slot.first = true;
}

double Trainer::distance_now(const Slot& slot) const {
  const Vec3& p = slot.env->pose().position;
  const double d =
      room_goal() ? slot.env->ground_truth().distance_to_target(p) : slot.goal_field->at(p);
  return std::isfinite(d) ? d : slot.distance;  // off the grid: no change
}

void Trainer::take_over(Slot& slot) const {
  slot.expert_drives = true;
  slot.expert = std::make_unique<GeodesicFollower>(slot.env->ground_truth());
}

Action Trainer::expert_action(Slot& slot) const {
  const GroundTruth& truth = slot.env->ground_truth();
  if (room_goal() && truth.in_target_region(truth.pose().position)) return Action::stop;
  // The follower remembers its own actions (to commit out of left-right dithering); where the
  // policy drives, those were not taken, so its label comes from a follower without memory.
  if (!slot.expert_drives) return GeodesicFollower(truth).next(truth.pose(), truth.aim_position());
  return slot.expert->next(truth.pose(), truth.aim_position());
}

void Trainer::step(Slot& slot, Action action) {
  slot.observation = slot.env->step(action);
  slot.first = false;
  const double d = distance_now(slot);
  // A step moves 0.25 m; a larger change is the grid's snapping, not progress.
  slot.reward = static_cast<float>(-std::clamp(d - slot.distance, -0.5, 0.5) - s_.slack_reward);
  slot.distance = d;
  if (d < slot.nearest - kProgress) {
    slot.nearest = d;
    slot.stalled = 0;
  } else {
    ++slot.stalled;
  }
  slot.done = slot.env->done();
  if (!slot.done) {
    if (slot.mapper) slot.beliefs = slot.mapper->update(slot.observation);
    if (slot.tracker) slot.goal = slot.tracker->update(slot.observation);
    return;
  }
  const EpisodeMetrics m = slot.env->metrics();
  if (room_goal()) {
    slot.success = m.success;
    slot.spl = m.spl;
  } else {
    slot.success = action == Action::stop && d < kPointGoalSuccess;
    slot.spl =
        slot.success ? slot.start_distance / std::max(slot.start_distance, m.path_length) : 0;
  }
  if (slot.success) slot.reward += static_cast<float>(s_.success_reward);
  start_episode(slot);
}

void Trainer::step_all(const std::vector<Action>& actions) {
  const int n = std::min<int>(s_.env_threads, static_cast<int>(slots_.size()));
  if (n == 1) {
    for (size_t e = 0; e < slots_.size(); ++e) step(*slots_[e], actions[e]);
    return;
  }
  std::exception_ptr failure;
  std::mutex mutex;
  std::vector<std::thread> threads;
  for (int k = 0; k < n; ++k)
    threads.emplace_back([&, k] {
      try {
        for (size_t e = k; e < slots_.size(); e += n) step(*slots_[e], actions[e]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
      }
    });
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
}

// The running success and SPL over the latest episodes (at least 100 when there are).
class EpisodeWindow {
 public:
  void add(double episodes, double successes, double spl) {
    updates_.push_back({episodes, successes, spl});
    total_ = add_to(total_, updates_.back(), 1);
    while (updates_.size() > 1 && total_[0] - updates_.front()[0] >= 100) {
      total_ = add_to(total_, updates_.front(), -1);
      updates_.pop_front();
    }
  }
  int episodes() const { return static_cast<int>(total_[0]); }
  double success() const { return total_[0] > 0 ? total_[1] / total_[0] : 0; }
  double spl() const { return total_[0] > 0 ? total_[2] / total_[0] : 0; }

 private:
  using Sums = std::array<double, 3>;
  static Sums add_to(Sums a, const Sums& b, double sign) {
    for (int i = 0; i < 3; ++i) a[i] += sign * b[i];
    return a;
  }
  std::deque<Sums> updates_;
  Sums total_{};
};

// Every update allocates and frees the same few hundred megabytes of tensors; glibc's
// defaults hand them back to the kernel each time, and the page faults of taking them again
// cost more than the network (docs/performance.md). Keep them in the heap.
void keep_freed_memory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 256 << 20);
#endif
}

void Trainer::set_up() {
  torch::manual_seed(mix64(s_.seed + 7919 * world_.rank));
  if (!s_.init.empty()) {
    config_ = policy::load(s_.init)->config();
  } else {
    config_.task = s_.task;
    config_.rgb = s_.rgb;
    config_.maps = s_.maps != "none";
    config_.width = s_.width;
    config_.feature = s_.feature;
    config_.hidden = s_.hidden;
    config_.layers = s_.layers;
  }
  if (config_.task != s_.task || config_.maps != (s_.maps != "none") || config_.rgb != s_.rgb)
    throw Error(s_.init + ": its policy takes other inputs than --task and --inputs give");
  net_ = policy::Net(config_);
  if (!s_.init.empty()) {
    torch::serialize::InputArchive archive;
    model_file::open(s_.init, policy::kModelKind, archive);
    model_file::load_into(*net_, archive, s_.init);
    net_->to(torch::kFloat);
  }
  optimizer_ = std::make_unique<torch::optim::Adam>(
      net_->parameters(), torch::optim::AdamOptions(s_.learning_rate).eps(1e-5));
  const std::string checkpoint = s_.out + ".ckpt";
  std::error_code ec;
  if (s_.resume && std::filesystem::exists(checkpoint, ec)) {
    std::string extra;
    update_ = model_file::load_checkpoint(*net_, *optimizer_, checkpoint, &extra);
    const json progress = json::parse(extra, nullptr, false);
    if (!progress.is_object()) throw Error(checkpoint + ": no training progress in the checkpoint");
    frames_ = progress.value("frames", int64_t{0});
    earlier_seconds_ = progress.value("seconds", 0.0);
  }
  remaining_ = remaining_budget(earlier_seconds_);
  group_.broadcast_parameters(*net_);
  net_->train();

  const int E = s_.envs, T = s_.rollout;
  for (int e = 0; e < E; ++e) {
    slots_.push_back(
        std::make_unique<Slot>(mix64(s_.seed * 1000003 + world_.rank * 131 + e + update_)));
    start_episode(*slots_.back());
  }
  inputs_ = policy::Inputs::zeros(config_, static_cast<int64_t>(T) * E);
  next_inputs_ = policy::Inputs::zeros(config_, E);
  const auto long_tensor = [&] { return torch::zeros({T, E}, torch::kInt64); };
  masks_ = torch::zeros({T, E}), actions_ = long_tensor(), expert_ = long_tensor();
  old_log_probs_ = torch::zeros({T, E}), values_ = torch::zeros({T, E});
  rewards_ = torch::zeros({T, E}), dones_ = torch::zeros({T, E});
  state_ = net_->initial_state(E);
  rng_ = Rng(mix64(s_.seed + 31 * world_.rank));
}

void Trainer::fill_rows(policy::Inputs& in, int64_t first_row) const {
  for (size_t e = 0; e < slots_.size(); ++e) {
    const Slot& slot = *slots_[e];
    in.fill(first_row + static_cast<int64_t>(e), config_, slot.observation,
            config_.task == "pointnav" ? std::optional<Eigen::Vector2d>(slot.goal) : std::nullopt,
            slot.beliefs ? &*slot.beliefs : nullptr);
  }
}

Trainer::Tally Trainer::collect(bool imitating, double expert_share) {
  torch::NoGradGuard no_grad;
  const int E = s_.envs, T = s_.rollout;
  rollout_state_ = {std::get<0>(state_).detach(), std::get<1>(state_).detach()};
  Tally tally;
  tally.steps = T;
  std::vector<Action> chosen(E);
  for (int t = 0; t < T; ++t) {
    fill_rows(inputs_, static_cast<int64_t>(t) * E);
    for (int e = 0; e < E; ++e) {
      Slot& slot = *slots_[e];
      masks_[t][e] = slot.first ? 0.0f : 1.0f;
      if (slot.first) slot.expert_drives = imitating && rng_.bernoulli(expert_share);
      if (imitating) expert_[t][e] = static_cast<int64_t>(expert_action(slot));
    }
    const policy::Output out = net_->forward(inputs_.select(torch::arange(t * E, (t + 1) * E)), 1,
                                             E, masks_[t].view({1, E}), state_);
    state_ = out.state;
    const torch::Tensor log_probs = torch::log_softmax(out.logits[0], -1);
    const torch::Tensor sampled = torch::multinomial(log_probs.exp(), 1).view({E});
    const torch::Tensor likeliest = log_probs.argmax(-1);
    for (int e = 0; e < E; ++e) {
      if (imitating) {
        const int64_t label = expert_[t][e].item<int64_t>();
        tally.agreed += likeliest[e].item<int64_t>() == label;
        tally.labels[label] += 1;
      }
      // While imitating, the policy drives greedily, as it will at inference: a sampled
      // STOP ends an episode long before its end (a 2% chance a step ends most of them).
      const int64_t a = slots_[e]->expert_drives ? expert_[t][e].item<int64_t>()
                        : imitating              ? likeliest[e].item<int64_t>()
                                                 : sampled[e].item<int64_t>();
      chosen[e] = static_cast<Action>(a);
      actions_[t][e] = a;
      old_log_probs_[t][e] = log_probs[e][a];
      values_[t][e] = out.values[0][e];
    }
    step_all(chosen);
    for (int e = 0; e < E; ++e) {
      const Slot& slot = *slots_[e];
      rewards_[t][e] = slot.reward;
      dones_[t][e] = slot.done ? 1.0f : 0.0f;
      if (slot.done && !slot.expert_drives) {  // the policy's own episodes only
        tally.episodes += 1;
        tally.successes += slot.success;
        tally.spl_sum += slot.spl;
      }
    }
    if (imitating && s_.dagger_patience > 0)
      for (auto& slot : slots_)
        if (!slot->first && !slot->expert_drives && slot->stalled >= s_.dagger_patience) {
          take_over(*slot);
          tally.episodes += 1;  // the policy's episode, failed
          tally.takeovers += 1;
        }
    if (world_.distributed() && t + 1 < T && t + 1 >= s_.min_rollout_share * T &&
        group_.rollouts_done(update_) >= std::ceil(s_.preempt_share * world_.size)) {
      tally.steps = t + 1;  // a straggler: the others are done
      break;
    }
  }
  if (tally.steps == T) group_.rollout_done(update_);
  return tally;
}

void Trainer::estimate_advantages(int steps) {
  torch::NoGradGuard no_grad;
  const int E = s_.envs;
  // The value of the state the rollout ends in (a preempted rollout's too), which goes on.
  fill_rows(next_inputs_, 0);
  torch::Tensor next_masks = torch::ones({1, E});
  for (int e = 0; e < E; ++e)
    if (slots_[e]->first) next_masks[0][e] = 0.0f;
  const torch::Tensor next_value = net_->forward(next_inputs_, 1, E, next_masks, state_).values[0];

  // GAE over the steps collected.
  torch::Tensor advantages = torch::zeros({steps, E});
  torch::Tensor gae = torch::zeros({E});
  for (int t = steps - 1; t >= 0; --t) {
    const torch::Tensor following = t == steps - 1 ? next_value : values_[t + 1];
    const torch::Tensor continues = 1 - dones_[t];
    const torch::Tensor delta = rewards_[t] + s_.gamma * following * continues - values_[t];
    gae = delta + s_.gamma * s_.tau * continues * gae;
    advantages[t] = gae;
  }
  returns_ = advantages + values_.slice(0, 0, steps);
  advantages_ = (advantages - advantages.mean()) / (advantages.std() + 1e-5);
}

double Trainer::remaining_budget(double seconds) const {
  if (!s_.linear_decay) return 1;
  double spent = static_cast<double>(frames_) / static_cast<double>(s_.frames);
  if (s_.max_minutes > 0) spent = std::max(spent, seconds / (60 * s_.max_minutes));
  return std::clamp(1 - spent, 0.0, 1.0);
}

// Epochs of minibatches of whole environments' sequences: the clipped PPO objective, or the
// expert's labels while imitating; the value head learns the returns either way. While
// imitating, the value loss trains the value head alone: through the shared encoder and
// LSTM its gradient, the larger while returns are unknown, took most of the clipped norm
// and kept the room-navigation policies at the expert's commonest action (docs/results.md).
Trainer::Losses Trainer::learn(int steps, bool imitating) {
  const int E = s_.envs, B = E / s_.minibatches;
  for (auto& group : optimizer_->param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate(imitating));
  const double clip = s_.clip * remaining_;
  Losses sums;
  int passes = 0;
  const int epochs = imitating ? s_.imitation_epochs : s_.ppo_epochs;
  for (int epoch = 0; epoch < epochs; ++epoch) {
    const torch::Tensor order = torch::randperm(E, torch::kInt64);
    for (int mb = 0; mb < s_.minibatches; ++mb) {
      const torch::Tensor envs = order.slice(0, mb * B, (mb + 1) * B);
      const torch::Tensor rows =
          (torch::arange(steps, torch::kInt64).unsqueeze(1) * E + envs.unsqueeze(0)).view({-1});
      const auto pick = [&](const torch::Tensor& t) {
        return t.slice(0, 0, steps).index_select(1, envs);
      };
      const policy::State h0 = {std::get<0>(rollout_state_).index_select(1, envs),
                                std::get<1>(rollout_state_).index_select(1, envs)};
      const policy::Output out =
          net_->forward(inputs_.select(rows), steps, B, pick(masks_), h0, !imitating);
      const torch::Tensor log_probs = torch::log_softmax(out.logits, -1);
      const torch::Tensor taken = log_probs.gather(-1, pick(actions_).unsqueeze(-1)).squeeze(-1);
      const torch::Tensor entropy = -(log_probs.exp() * log_probs).sum(-1).mean();
      const torch::Tensor value_loss = 0.5 * (pick(returns_) - out.values).pow(2).mean();
      torch::Tensor loss;
      if (imitating) {
        const torch::Tensor il =
            torch::nll_loss(log_probs.view({-1, policy::kNumActions}), pick(expert_).reshape({-1}));
        loss = il + s_.value_coef * value_loss;
        sums.imitation += il.item<double>();
      } else {
        const torch::Tensor adv = pick(advantages_);
        const torch::Tensor ratio = (taken - pick(old_log_probs_)).exp();
        const torch::Tensor surrogate =
            torch::min(ratio * adv, ratio.clamp(1 - clip, 1 + clip) * adv).mean();
        loss = -surrogate + s_.value_coef * value_loss - s_.entropy_coef * entropy;
        sums.policy += -surrogate.item<double>();
      }
      sums.value += value_loss.item<double>();
      sums.entropy += entropy.item<double>();
      ++passes;
      optimizer_->zero_grad();
      loss.backward();
      group_.average_gradients(*net_);
      torch::nn::utils::clip_grad_norm_(net_->parameters(), s_.max_grad_norm);
      optimizer_->step();
    }
  }
  return {sums.policy / passes, sums.value / passes, sums.entropy / passes,
          sums.imitation / passes};
}

PolicyUpdateReport Trainer::run(const PolicyTrainHooks& hooks) {
  keep_freed_memory();
  torch::set_num_threads(1);  // one intra-op thread a worker (docs/performance.md)
  set_up();
  const bool root = world_.rank == 0;
  const auto out_of_budget = [&](double seconds) {
    return frames_ >= s_.frames || (s_.max_minutes > 0 && seconds >= 60 * s_.max_minutes);
  };
  PolicyUpdateReport report;
  report.update = update_, report.frames = report.resumed_frames = frames_;
  report.seconds = earlier_seconds_;
  report.workers = world_.size;
  // A finished run resumed trains nothing (every rank read the same checkpoint).
  bool stop = out_of_budget(earlier_seconds_);
  const int64_t resumed_frames = frames_;
  EpisodeWindow window;
  const auto start = Clock::now();
  while (!stop) {
    const auto update_start = Clock::now();
    const bool imitating = frames_ < s_.imitation_frames;
    const int stage = imitating ? static_cast<int>(frames_ * (s_.dagger_rounds + 1) /
                                                   std::max<int64_t>(s_.imitation_frames, 1))
                                : 0;
    // Whole episodes are the expert's with this probability, the rest the policy's (whose
    // episodes measure it): all of them while cloning, then 1/2, 1/4, ... in the DAgger rounds.
    const double expert_share = imitating ? std::ldexp(1.0, -stage) : 0;

    const Tally tally = collect(imitating, expert_share);
    estimate_advantages(tally.steps);
    const Losses losses = learn(tally.steps, imitating);

    // The world's totals, and whether to stop (rank 0 decides for all).
    const double seconds =
        earlier_seconds_ + std::chrono::duration<double>(Clock::now() - start).count();
    const double reward_sum = rewards_.slice(0, 0, tally.steps).sum().item<double>();
    const std::vector<double> totals = group_.sum(
        {static_cast<double>(tally.steps) * s_.envs, tally.episodes, tally.successes, tally.spl_sum,
         reward_sum, static_cast<double>(tally.steps), tally.agreed, tally.labels[0],
         tally.labels[1], tally.labels[2], tally.labels[3], tally.takeovers});
    const double frames = totals[0];
    ++update_;
    frames_ += static_cast<int64_t>(frames);
    window.add(totals[1], totals[2], totals[3]);
    // Rank 0's clock decides for all, so that every rank steps at the same rate.
    const std::vector<double> verdict =
        group_.sum({root && out_of_budget(seconds) ? 1.0 : 0.0, root ? seconds : 0.0});
    stop = verdict[0] > 0;
    const double rate = learning_rate(imitating);  // the step just taken
    remaining_ = remaining_budget(verdict[1]);

    report = {};
    report.resumed_frames = resumed_frames;
    report.update = update_;
    report.frames = frames_;
    report.seconds = seconds;
    report.frames_per_second =
        frames / std::max(1e-9, std::chrono::duration<double>(Clock::now() - update_start).count());
    report.phase = imitating ? "imitation" : "ppo";
    report.expert_share = expert_share;
    if (imitating) {
      report.expert_agreement = totals[6] / std::max(1.0, frames);
      report.expert_majority =
          *std::max_element(totals.begin() + 7, totals.begin() + 11) / std::max(1.0, frames);
    }
    report.reward = totals[4] / std::max(1.0, frames);
    report.episodes = static_cast<int>(totals[1]);
    report.takeovers = static_cast<int>(totals[11]);
    report.success = window.success();
    report.spl = window.spl();
    report.window_episodes = window.episodes();
    report.policy_loss = losses.policy;
    report.value_loss = losses.value;
    report.entropy = losses.entropy;
    report.imitation_loss = losses.imitation;
    report.learning_rate = rate;
    report.workers = world_.size;
    report.rollout_share = totals[5] / (static_cast<double>(s_.rollout) * world_.size);
    if (root) {
      if (stop || update_ % s_.checkpoint_every == 0)
        model_file::save_checkpoint(*net_, *optimizer_, static_cast<int>(update_), s_.out + ".ckpt",
                                    json{{"frames", frames_}, {"seconds", seconds}}.dump());
      if (hooks.update_done) hooks.update_done(report);
    }
  }
  if (root) policy::save(net_, s_.out, {{"frames", frames_}, {"updates", update_}});
  group_.barrier();
  return report;
}

}  // namespace

PolicyUpdateReport train_policy(const HouseSet& houses, const std::vector<Episode>& episodes,
                                const SensorFactory& make_sensors,
                                const PolicyTrainSettings& settings,
                                const PolicyTrainHooks& hooks) {
  check(settings, episodes.size());
  Trainer trainer(houses, episodes, make_sensors, settings);
  return trainer.run(hooks);
}

}  // namespace unscene
