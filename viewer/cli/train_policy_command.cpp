#include "viewer/cli/train_policy_command.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "agent/distributed.h"
#include "agent/policy.h"
#include "agent/ppo.h"
#include "agent/presets.h"
#include "render/renderer.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house_plan.h"
#include "viewer/cli/train_support.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

struct PolicyCommand {
  PolicyTrainSettings train;
  std::string houses;
  std::string split = "train";
  int episodes = 1000;  // the pool training episodes are drawn from
  std::string inputs;   // default: depth (pointnav), rgb,depth (roomnav)
  std::string val;      // held-out houses for the card
  int val_episodes = 50;
  int resolution = 128;
  std::string renderer = "embree";
  int workers = 1;
};

// The houses of a split; throws Error when there are none.
std::vector<std::string> split_ids(const HouseSet& houses, const std::string& dir,
                                   const std::string& split_name) {
  const auto split = parse_split(split_name);
  if (!split) throw UsageError("--split must be train, val or test, not '" + split_name + "'");
  std::vector<std::string> ids;
  for (const std::string& id : houses.ids())
    if (load_house_plan(houses.dir() / (id + ".house.json")).split == *split) ids.push_back(id);
  if (ids.empty()) throw Error(dir + ": no " + split_name + " houses");
  return ids;
}

// --inputs into the settings: a comma list of depth, rgb, maps (predicted by --mapper) and
// gtmaps.
void apply_inputs(PolicyCommand& c) {
  PolicyTrainSettings& s = c.train;
  std::string list = c.inputs.empty() ? (s.task == "pointnav" ? "depth" : "rgb,depth") : c.inputs;
  bool depth = false;
  std::stringstream items(list);
  for (std::string item; std::getline(items, item, ',');) {
    if (item == "depth")
      depth = true;
    else if (item == "rgb")
      s.rgb = true;
    else if (item == "maps")
      s.maps = "predicted";
    else if (item == "gtmaps")
      s.maps = "gt";
    else
      throw UsageError("--inputs: unknown input '" + item + "' (known: depth, rgb, maps, gtmaps)");
  }
  if (!depth) throw UsageError("--inputs must include depth: every policy sees it");
}

SensorFactory sensor_factory(const std::string& renderer, int resolution) {
  CameraSettings camera;
  camera.width = camera.height = resolution;
  check_camera(camera);
  return [renderer, camera](const House& house) -> std::unique_ptr<Sensors> {
    return std::make_unique<RendererSensors>(make_renderer(renderer, house.scene, camera));
  };
}

struct Score {
  double success = 0, spl = 0;
  int episodes = 0;
};

// An agent preset's mean success and SPL on `episodes`, two episodes at a time.
Score score(const HouseSet& houses, const std::vector<Episode>& episodes, const AgentOptions& agent,
            const SensorFactory& make_sensors) {
  check_agent_options(agent);
  std::vector<EpisodeMetrics> metrics(episodes.size());
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex mutex;
  const auto worker = [&] {
    try {
      for (size_t i = next++; i < episodes.size(); i = next++) {
        const House& house = houses.get(episodes[i].scene_id);
        const auto sensors = make_sensors(house);
        metrics[i] = run_episode(house, episodes[i], agent, i + 1, sensors.get()).metrics;
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      next = episodes.size();
    }
  };
  std::thread other(worker);
  worker();
  other.join();
  if (failure) std::rethrow_exception(failure);
  Score s;
  for (const EpisodeMetrics& m : metrics) {
    s.success += m.success;
    s.spl += m.spl;
  }
  s.episodes = static_cast<int>(episodes.size());
  s.success /= std::max(1, s.episodes);
  s.spl /= std::max(1, s.episodes);
  return s;
}

// The agents a card compares: the preset a trained policy is measured as, the baseline that
// needs no learning (its prior), and, for a fine-tuned policy, the policy it started from.
struct CardAgents {
  AgentOptions policy, prior;
  std::optional<AgentOptions> started_from;
};

CardAgents card_agents(const PolicyTrainSettings& s) {
  AgentOptions policy, baseline;
  std::optional<AgentOptions> started_from;
  if (!s.finetune_on.empty()) {
    policy = {s.finetune_on, "policy"};
    baseline = {s.finetune_on, "planner"};
    started_from = policy;
    started_from->policy = s.init;
  } else if (s.task == "pointnav") {
    policy = {"gtpoint+pointnav", "policy"};
    baseline = {"gtpoint+pointnav", "planner"};
  } else {
    policy = {s.maps == "gt"          ? "gtmaps+policy"
              : s.maps == "predicted" ? "mapgen+policy"
                                      : "vanilla-policy",
              "planner"};
    baseline = {"random", "planner"};
  }
  policy.policy = s.out;
  if (s.maps == "predicted") policy.mapper = s.mapper;
  return {policy, baseline, started_from};
}

std::vector<std::string> own_arguments() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> args;
  for (std::string arg; std::getline(in, arg, '\0');) args.push_back(arg);
  if (!args.empty()) args.erase(args.begin());
  return args;
}

// The card's account of the imitation phase, up to the PPO that follows it.
std::string imitation_phrase(const PolicyTrainSettings& s) {
  if (s.imitation_frames == 0) return "no imitation; ";
  std::ostringstream out;
  out << "imitation for " << s.imitation_frames << " frames (" << s.dagger_rounds
      << " DAgger rounds, "
      << (s.dagger_rounds > 0 && s.dagger_patience > 0
              ? "the expert taking over after " + std::to_string(s.dagger_patience) +
                    " steps without progress, "
              : "")
      << s.imitation_epochs << " epochs a rollout at learning rate " << s.imitation_learning_rate
      << "), then ";
  return out.str();
}

void train_policy_command(PolicyCommand c, const std::string& command) {
  if (c.workers < 1) throw UsageError("--workers must be at least 1");
  const WorldInfo world = world_from_environment();
  if (c.workers > 1 && !world.distributed()) {
    // The launcher: N copies of this command, each a DD-PPO worker.
    const int status = spawn_workers(c.workers, own_arguments());
    if (status != 0)
      throw Error("train policy: a worker failed (exit status " + std::to_string(status) + ")");
    return;
  }
  const bool root = world.rank == 0;
  apply_inputs(c);
  PolicyTrainSettings& s = c.train;
  if (!s.finetune_on.empty() && s.init.empty())
    s.init = default_models_dir() + "/policy-pointnav.pt";
  const HouseSet houses(c.houses);
  const std::vector<std::string> ids = split_ids(houses, c.houses, c.split);
  const std::vector<Episode> episodes = generate_episodes(houses, ids, c.episodes, s.seed);
  const SensorFactory make_sensors = sensor_factory(c.renderer, c.resolution);
  if (root)
    std::printf("train policy: %s, %zu episodes in %zu %s houses, %d worker(s)\n", s.task.c_str(),
                episodes.size(), ids.size(), c.split.c_str(), world.size);

  EpochLog log(s.out, s.resume);
  Progress bar("frames", static_cast<long>(s.frames), root);
  int64_t shown = log.last().value("frames", int64_t{0});
  bar.advance(static_cast<long>(shown));
  PolicyTrainHooks hooks;
  hooks.update_done = [&](const PolicyUpdateReport& r) {
    char note[160];
    std::snprintf(note, sizeof note, "%s  %.0f frames/s  SPL %.3f  success %.3f  reward %+.3f",
                  r.phase.c_str(), r.frames_per_second, r.spl, r.success, r.reward);
    bar.note(note);
    bar.advance(static_cast<long>(r.frames - shown));
    shown = r.frames;
    log.add({{"update", r.update},
             {"frames", r.frames},
             {"seconds", r.seconds},
             {"frames_per_second", r.frames_per_second},
             {"phase", r.phase},
             {"expert_share", r.expert_share},
             {"expert_agreement", r.expert_agreement},
             {"expert_majority", r.expert_majority},
             {"reward", r.reward},
             {"episodes", r.episodes},
             {"takeovers", r.takeovers},
             {"success", r.success},
             {"spl", r.spl},
             {"window_episodes", r.window_episodes},
             {"policy_loss", r.policy_loss},
             {"value_loss", r.value_loss},
             {"entropy", r.entropy},
             {"imitation_loss", r.imitation_loss},
             {"learning_rate", r.learning_rate},
             {"workers", r.workers},
             {"rollout_share", r.rollout_share}});
  };
  const json before = log.last();  // a resumed run's last update
  PolicyUpdateReport last = train_policy(houses, episodes, make_sensors, s, hooks);
  bar.finish();
  if (!root) return;
  const bool resumed = last.resumed_frames > 0;
  if (last.phase.empty() && resumed) {
    // A finished run resumed trained nothing: its training episodes are its log's.
    std::printf("train policy: %s had finished its budget; nothing to train\n", s.out.c_str());
    last.spl = before.value("spl", 0.0);
    last.success = before.value("success", 0.0);
    last.window_episodes = before.value("window_episodes", 0);
    last.workers = before.value("workers", last.workers);
  }
  std::printf("trained: %lld frames in %.0f s; training episodes: SPL %.3f, success %.3f\n",
              static_cast<long long>(last.frames), last.seconds, last.spl, last.success);

  std::ostringstream metrics;
  if (!c.val.empty()) {
    const HouseSet val_houses(c.val);
    const std::vector<Episode> val =
        generate_episodes(val_houses, split_ids(val_houses, c.val, "val"), c.val_episodes, 1);
    const CardAgents agents = card_agents(s);
    const AgentOptions &policy = agents.policy, &baseline = agents.prior;
    const Score mine = score(val_houses, val, policy, make_sensors);
    const Score base = score(val_houses, val, baseline, make_sensors);
    std::optional<Score> before;
    if (agents.started_from) before = score(val_houses, val, *agents.started_from, make_sensors);
    const auto row = [](const std::string& name, const Score& v) {
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %.3f | %.3f |\n", name.c_str(), v.success, v.spl);
      return std::string(line);
    };
    char verdict[128];
    std::snprintf(verdict, sizeof verdict,
                  "The policy %s its prior on these episodes (SPL %.3f against %.3f).",
                  mine.spl > base.spl ? "beats" : "does not beat", mine.spl, base.spl);
    metrics << "Validation: " << val.size() << " episodes (seed 1) in the val houses of `" << c.val
            << "`, sensors " << c.resolution << " px (" << c.renderer << "); the policy "
            << (policy.policy_sample ? "draws its actions (seeded per episode)"
                                     : "takes its likeliest actions")
            << ".\n\n"
            << "| agent | success | SPL |\n|---|---|---|\n"
            << row("this policy: `" + policy.preset + "` with it", mine)
            << (before ? row("the policy it was fine-tuned from, `" + s.init + "`", *before) : "")
            << row("prior, the baseline without learning: `" + baseline.preset + "`" +
                       (s.task == "pointnav" ? " with the depth planner" : ""),
                   base)
            << "\n"
            << verdict << "\n\n";
    if (before)
      metrics << "Fine-tuning " << (mine.spl > before->spl ? "improved" : "did not improve")
              << " the policy on these episodes.\n\n";
    std::printf(
        "validation (%zu episodes): this policy SPL %.3f success %.3f; %s SPL %.3f "
        "success %.3f\n",
        val.size(), mine.spl, mine.success, baseline.preset.c_str(), base.spl, base.success);
  }
  char tail[256];
  std::snprintf(tail, sizeof tail,
                "Training episodes (the latest %d): SPL %.3f, success %.3f; %lld frames, %lld "
                "updates, %d worker(s).\n",
                last.window_episodes, last.spl, last.success, static_cast<long long>(last.frames),
                static_cast<long long>(last.update), last.workers);
  metrics << tail;

  const PolicyInputs net = check_policy_model(s.out);  // --init's sizes, where given
  std::ostringstream md;
  md << "# Policy: " << fs::path(s.out).filename().string() << "\n\n"
     << "Written by `unscene train policy` when it finished; do not edit by hand.\n\n"
     << "- Command: `" << command << "`\n"
     << "- Task: " << s.task
     << (s.finetune_on.empty() ? ""
                               : ", fine-tuned from `" + s.init + "` on the points `" +
                                     s.finetune_on + "` predicts, rewarded for the target room")
     << "; inputs: depth" << (s.rgb ? ", RGB" : "")
     << (s.maps == "gt"          ? ", ground-truth maps"
         : s.maps == "predicted" ? ", predicted maps (" + s.mapper + ")"
                                 : "")
     << (s.task == "pointnav" ? ", goal vector" : ", target type") << ", previous action\n"
     << "- Net: encoder width " << net.width << ", feature " << net.feature << ", LSTM "
     << net.layers << " x " << net.hidden << " (agent/policy_net.h)\n"
     << "- Training: seed " << s.seed << "; " << c.episodes << " episodes of the " << c.split
     << " houses of `" << c.houses << "`; " << s.envs << " environments a worker, rollouts of "
     << s.rollout << "; "
     << (s.init.empty() || !s.finetune_on.empty()
             ? ""
             : "started from the policy `" + s.init + "` (its card says how it was trained); ")
     << imitation_phrase(s) << "PPO at " << s.learning_rate
     << (s.linear_decay ? ", falling linearly to zero over the budget with the clip range" : "")
     << "\n"
     << "- Training time: " << static_cast<int>(last.seconds / 60 + 0.5) << " min on this machine ("
     << std::thread::hardware_concurrency() << " hardware threads), one LibTorch thread a worker\n"
     << (!resumed ? ""
         : last.phase.empty()
             ? "- Resumed (`--resume`) with its budget spent: nothing trained, this card was "
               "written again\n"
             : "- Resumed (`--resume`) from its checkpoint at " +
                   std::to_string(last.resumed_frames) +
                   " frames; the log beside the model holds every update of every run\n")
     << "- File: " << fs::file_size(s.out) << " bytes (half-precision weights)\n\n"
     << "## Metrics\n\n"
     << metrics.str();
  write_file_atomic(fs::path(s.out).replace_extension(".md"), md.str());
}

}  // namespace

void add_policy_train_command(CLI::App* train, const std::string& command_line) {
  auto c = std::make_shared<PolicyCommand>();
  CLI::App* cmd = train->add_subcommand(
      "policy",
      "Train a navigation policy by PPO (DD-PPO with --workers), imitation first if asked");
  PolicyTrainSettings& s = c->train;
  cmd->add_option("--houses", c->houses, "directory of *.house.json plans")->required();
  cmd->add_option("--split", c->split, "train on the houses of this split")->capture_default_str();
  cmd->add_option("--episodes", c->episodes, "episodes generated to draw from")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--out", s.out, "the policy model file (OUT.ckpt: its checkpoint)")->required();
  cmd->add_option("--task", s.task, "pointnav (the aim point) or roomnav (the target room)")
      ->capture_default_str();
  cmd->add_option("--inputs", c->inputs,
                  "comma list of depth, rgb, maps (by --mapper), gtmaps; default depth "
                  "(pointnav) or rgb,depth (roomnav)");
  cmd->add_option("--mapper", s.mapper, "the mapper model of --inputs maps");
  cmd->add_option("--init", s.init, "a policy model file to start from (fine-tuning)");
  cmd->add_option("--finetune-on", s.finetune_on,
                  "pointnav: fine-tune on the points this RoomNav preset predicts, rewarded for "
                  "the target room (--init: the shipped policy-pointnav.pt unless given)");
  cmd->add_option("--frames", s.frames, "frames to train on, over every worker")
      ->capture_default_str();
  cmd->add_option("--max-minutes", s.max_minutes, "wall-time budget (0: none)")
      ->capture_default_str();
  cmd->add_option("--imitation-frames", s.imitation_frames,
                  "frames of behaviour cloning and DAgger on the shortest-path follower first")
      ->capture_default_str();
  cmd->add_option("--dagger-rounds", s.dagger_rounds,
                  "DAgger rounds after cloning; the expert drives 1/2, 1/4, ... of the episodes")
      ->capture_default_str();
  cmd->add_option("--dagger-patience", s.dagger_patience,
                  "DAgger: steps a policy's episode may go without getting nearer before the "
                  "expert takes it over (0: never)")
      ->capture_default_str();
  cmd->add_option("--imitation-epochs", s.imitation_epochs, "passes over each imitation rollout")
      ->capture_default_str();
  cmd->add_option("--imitation-lr", s.imitation_learning_rate, "Adam learning rate of imitation")
      ->capture_default_str();
  cmd->add_option("--envs", s.envs, "environments a worker")->capture_default_str();
  cmd->add_option("--rollout", s.rollout, "steps a rollout")->capture_default_str();
  cmd->add_option("--lr", s.learning_rate, "Adam learning rate")->capture_default_str();
  cmd->add_flag("--linear-decay", s.linear_decay,
                "PPO's learning rate and clip range fall linearly to zero over the budget "
                "(habitat-baselines' use_linear_lr_decay, use_linear_clip_decay)");
  cmd->add_option("--entropy", s.entropy_coef, "entropy bonus")->capture_default_str();
  cmd->add_option("--width", s.width, "encoder's first-layer channels")->capture_default_str();
  cmd->add_option("--feature", s.feature, "visual feature size")->capture_default_str();
  cmd->add_option("--hidden", s.hidden, "LSTM units")->capture_default_str();
  cmd->add_option("--seed", s.seed, "seed of weights, episodes and sampling")
      ->capture_default_str();
  cmd->add_option("--resolution", c->resolution, "sensor side, a multiple of 64")
      ->capture_default_str();
  cmd->add_option("--renderer", c->renderer, "gl or embree")->capture_default_str();
  cmd->add_option("--env-threads", s.env_threads, "threads stepping a worker's environments")
      ->capture_default_str();
  cmd->add_option("--workers", c->workers,
                  "DD-PPO worker processes on this machine (elsewhere: RANK, WORLD_SIZE, "
                  "MASTER_ADDR, MASTER_PORT, or mpirun)")
      ->capture_default_str();
  cmd->add_option("--val", c->val, "held-out houses: the card compares the policy with a baseline");
  cmd->add_option("--val-episodes", c->val_episodes, "validation episodes")->capture_default_str();
  cmd->add_flag("--resume", s.resume, "continue from OUT.ckpt if it exists");
  cmd->callback([c, command_line] { train_policy_command(*c, command_line); });
}

}  // namespace unscene
