// The navigation policies (agent/policy.h) and their trainer (agent/ppo.h).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "agent/policy.h"
#include "agent/policy_net.h"
#include "agent/ppo.h"
#include "agent/presets.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

policy::Config small_config(const std::string& task) {
  policy::Config c;
  c.task = task;
  c.width = 8;
  c.feature = 32;
  c.hidden = 32;
  return c;
}

Observation blank_observation(int side) {
  Observation o;
  o.width = o.height = side;
  o.depth.assign(static_cast<size_t>(side) * side, 0.3f);
  o.rgb.assign(static_cast<size_t>(side) * side * 3, 128);
  return o;
}

SensorFactory embree_sensors(int side) {
  CameraSettings camera;
  camera.width = camera.height = side;
  return [camera](const House& house) -> std::unique_ptr<Sensors> {
    return std::make_unique<RendererSensors>(make_renderer("embree", house.scene, camera));
  };
}

// A tiny run's settings: two environments, one minibatch, rollouts of 32 steps.
PolicyTrainSettings tiny_run(const fs::path& out) {
  PolicyTrainSettings s;
  s.out = out.string();
  s.envs = 2;
  s.minibatches = 1;
  s.rollout = 32;
  return s;
}

// Two episodes in the second of two generated houses, and 64 px sensors: the tiny training
// runs.
struct TinyTrainingSet {
  HouseSet houses{testing::write_plans("policy-houses",
                                       {testing::three_room_plan(), testing::two_room_plan()})};
  std::vector<Episode> episodes = generate_episodes(houses, {houses.ids().back()}, 2, 3);
  SensorFactory sensors = embree_sensors(64);
};

TEST(Policy, InputsAverageTheImagesAndPutTheGoalInTheAgentsFrame) {
  policy::Config c = small_config("pointnav");
  policy::Inputs in = policy::Inputs::zeros(c, 1);
  Observation o = blank_observation(128);
  for (int x = 0; x < 128; ++x) o.depth[x] = 1.0f;  // the top row: the first output row's half
  o.previous_action = Action::turn_left;
  in.fill(0, c, o, Eigen::Vector2d(0, 3), nullptr);  // 3 m to the right
  EXPECT_NEAR(in.visual[0][0][0][0].item<float>(), 0.65f, 1e-6);
  EXPECT_NEAR(in.visual[0][0][5][5].item<float>(), 0.3f, 1e-6);
  EXPECT_NEAR(in.goal[0][0].item<float>(), 3.0f / 5, 1e-6);
  EXPECT_NEAR(in.goal[0][1].item<float>(), 0.0f, 1e-6);  // cos of a right angle
  EXPECT_NEAR(in.goal[0][2].item<float>(), 1.0f, 1e-6);
  EXPECT_NEAR(in.goal[0][3].item<float>(), 1.0f, 1e-6);
  EXPECT_EQ(in.previous[0].item<int64_t>(), 1 + static_cast<int64_t>(Action::turn_left));
  o.width = o.height = 100;
  EXPECT_THROW(in.fill(0, c, o, Eigen::Vector2d(0, 3), nullptr), Error);
}

TEST(Policy, AResetMaskForgetsTheEpisodeBefore) {
  torch::manual_seed(3);
  policy::Net net(small_config("roomnav"));
  net->eval();
  torch::NoGradGuard no_grad;
  const policy::Inputs in = policy::Inputs::zeros(net->config(), 2);
  in.visual.uniform_();
  // Two steps with the state reset before the second: the second's output is that of a
  // first step on the same input.
  const torch::Tensor reset = torch::tensor({1.0f, 0.0f}).view({2, 1});
  const policy::Output two = net->forward(in, 2, 1, reset, net->initial_state(1));
  const policy::Output one = net->forward(in.select(torch::tensor({int64_t{1}})), 1, 1,
                                          torch::ones({1, 1}), net->initial_state(1));
  EXPECT_TRUE(torch::allclose(two.logits[1], one.logits[0]));
  const policy::Output carried = net->forward(in, 2, 1, torch::ones({2, 1}), net->initial_state(1));
  EXPECT_FALSE(torch::allclose(carried.logits[1], one.logits[0]));
}

// Imitation trains the value head on detached features: the value loss must not reach the
// encoders and the LSTM, which then learn from the expert's labels alone.
TEST(Policy, ADetachedCriticTrainsTheValueHeadAlone) {
  torch::manual_seed(4);
  policy::Config config = small_config("roomnav");
  config.maps = true;
  policy::Net net(config);
  policy::Inputs in = policy::Inputs::zeros(config, 3);
  in.visual.uniform_();
  in.maps.uniform_();
  const auto value_gradients = [&](bool critic_trains_trunk) {
    net->zero_grad();
    const policy::Output out =
        net->forward(in, 3, 1, torch::ones({3, 1}), net->initial_state(1), critic_trains_trunk);
    out.values.sum().backward();
    std::map<std::string, double> norms;
    for (const auto& p : net->named_parameters()) {
      const std::string group = p.key().substr(0, p.key().find('.'));
      const torch::Tensor g = p.value().grad();
      norms[group] += g.defined() ? g.norm().item<double>() : 0.0;
    }
    return norms;
  };
  const std::map<std::string, double> detached = value_gradients(false);
  EXPECT_GT(detached.at("critic"), 0);
  for (const char* trunk : {"encoder", "map_encoder", "lstm", "target_embedding"})
    EXPECT_EQ(detached.at(trunk), 0) << trunk;
  EXPECT_EQ(detached.at("actor"), 0);
  const std::map<std::string, double> shared = value_gradients(true);
  for (const char* trunk : {"encoder", "map_encoder", "lstm"}) EXPECT_GT(shared.at(trunk), 0);
}

TEST(Policy, SavedModelsActAsTheyDidAndBadFilesNameThemselves) {
  const fs::path dir = testing::scratch_dir("policy-files");
  torch::manual_seed(5);
  policy::Net net(small_config("pointnav"));
  const std::string path = (dir / "p.pt").string();
  policy::save(net, path);
  net->eval();
  policy::Net loaded = policy::load(path);
  policy::Inputs in = policy::Inputs::zeros(net->config(), 1);
  in.visual.uniform_();
  in.goal.uniform_();
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(
      torch::equal(net->forward(in, 1, 1, torch::ones({1, 1}), net->initial_state(1)).logits,
                   loaded->forward(in, 1, 1, torch::ones({1, 1}), net->initial_state(1)).logits));
  EXPECT_EQ(check_policy_model(path).task, "pointnav");
  try {
    check_policy_model(path, "roomnav");
    FAIL() << "a point-goal policy passed as a room-navigation one";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  const std::string junk = (dir / "junk.pt").string();
  std::ofstream(junk) << "not a model";
  try {
    check_policy_model(junk);
    FAIL() << "junk loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(junk), std::string::npos) << e.what();
  }
}

// DAgger rounds: the untrained policy drives half the episodes greedily and soon stalls; the
// expert takes those over after --dagger-patience steps, each a failure of the policy's, and
// never with a patience of 0.
TEST(PolicyTraining, TheExpertTakesOverAStalledEpisodeInTheDaggerRounds) {
  const fs::path dir = testing::scratch_dir("policy-dagger");
  const TinyTrainingSet set;
  const HouseSet& houses = set.houses;
  const std::vector<Episode>& episodes = set.episodes;
  ASSERT_FALSE(episodes.empty());
  const SensorFactory& sensors = set.sensors;
  const auto run = [&](int patience) {
    PolicyTrainSettings s = tiny_run(dir / ("patience-" + std::to_string(patience) + ".pt"));
    s.envs = 4;
    s.frames = s.imitation_frames = 32 * 4 * 6;
    s.dagger_rounds = 1;  // three updates of cloning, then three with half the episodes
    s.dagger_patience = patience;
    int takeovers = 0, episodes_in_rounds = 0;
    PolicyTrainHooks hooks;
    hooks.update_done = [&](const PolicyUpdateReport& r) {
      EXPECT_LE(r.takeovers, r.episodes);
      if (r.expert_share == 1.0) {
        EXPECT_EQ(r.takeovers, 0) << "cloning has no policy episodes";
      }
      takeovers += r.takeovers;
      if (r.expert_share < 1.0) episodes_in_rounds += r.episodes;
    };
    train_policy(houses, episodes, sensors, s, hooks);
    return std::pair(takeovers, episodes_in_rounds);
  };
  const auto [taken, ended] = run(10);
  EXPECT_GT(taken, 0) << "an untrained policy never stalled for 10 steps";
  EXPECT_GE(ended, taken);
  EXPECT_EQ(run(0).first, 0);
}

// --linear-decay: imitation keeps its rate; in a budget of 8 updates, PPO's update k (from 0)
// steps at the rate times the share still to spend before it, 1 - k/8, down to 1/8 of it in
// the last, and a run without the flag steps at the rate throughout.
TEST(PolicyTraining, LinearDecayTakesThePpoLearningRateTowardsZero) {
  const fs::path dir = testing::scratch_dir("policy-decay");
  const TinyTrainingSet set;
  const auto rates = [&](bool decay) {
    PolicyTrainSettings s = tiny_run(dir / (decay ? "decay.pt" : "constant.pt"));
    const int64_t per_update = s.rollout * s.envs;
    s.frames = 8 * per_update;
    s.imitation_frames = 2 * per_update;
    s.dagger_rounds = 0;
    s.linear_decay = decay;
    std::vector<double> lr;
    PolicyTrainHooks hooks;
    hooks.update_done = [&](const PolicyUpdateReport& r) {
      EXPECT_EQ(r.phase, lr.size() < 2 ? "imitation" : "ppo");
      lr.push_back(r.learning_rate);
    };
    train_policy(set.houses, set.episodes, set.sensors, s, hooks);
    return std::pair(lr, s);
  };
  const auto [decayed, s] = rates(true);
  ASSERT_EQ(decayed.size(), 8u);
  for (size_t k = 0; k < decayed.size(); ++k) {
    const double expected =
        k < 2 ? s.imitation_learning_rate : s.learning_rate * (1 - static_cast<double>(k) / 8);
    EXPECT_NEAR(decayed[k], expected, 1e-12) << "update " << k;
  }
  const std::vector<double> constant = rates(false).first;
  ASSERT_EQ(constant.size(), 8u);
  EXPECT_DOUBLE_EQ(constant.back(), s.learning_rate);
}

// A tiny seeded run: two episodes, cloning of the shortest-path follower. The policy must
// learn to copy it: its likeliest action agrees with the expert's on more steps than the
// expert's commonest action does (what ignoring the inputs gives), and checkpoints resume.
TEST(PolicyTraining, ImitationLearnsTheExpertsActionsAndResumes) {
  const fs::path dir = testing::scratch_dir("policy-training");
  const TinyTrainingSet set;
  const HouseSet& houses = set.houses;
  const std::vector<Episode>& episodes = set.episodes;
  ASSERT_FALSE(episodes.empty());
  const SensorFactory& sensors = set.sensors;
  PolicyTrainSettings s = tiny_run(dir / "tiny.pt");
  s.imitation_epochs = 8;
  s.frames = 32 * 2 * 30;
  s.imitation_frames = s.frames;
  s.dagger_rounds = 0;  // cloning only: the DAgger rounds' own episodes need longer
  s.checkpoint_every = 5;
  std::vector<PolicyUpdateReport> reports;
  PolicyTrainHooks hooks;
  hooks.update_done = [&](const PolicyUpdateReport& r) { reports.push_back(r); };
  train_policy(houses, episodes, sensors, s, hooks);
  ASSERT_EQ(reports.size(), 30u);
  EXPECT_EQ(reports.front().phase, "imitation");
  EXPECT_DOUBLE_EQ(reports.front().expert_share, 1.0);
  EXPECT_DOUBLE_EQ(reports.back().expert_share, 1.0);
  EXPECT_GT(reports.front().imitation_loss, 1.2);
  // The last five updates of cloning.
  double agreement = 0, majority = 0;
  for (size_t i = reports.size() - 5; i < reports.size(); ++i) {
    agreement += reports[i].expert_agreement / 5;
    majority += reports[i].expert_majority / 5;
  }
  EXPECT_GT(agreement, majority + 0.1) << "the policy ignores its inputs";
  EXPECT_LT(reports.back().imitation_loss, reports.front().imitation_loss);
  EXPECT_TRUE(fs::exists(s.out));
  EXPECT_TRUE(fs::exists(s.out + ".ckpt"));
  EXPECT_EQ(check_policy_model(s.out).task, "pointnav");

  // Resumed with a larger budget and no imitation left: PPO updates continue the count.
  s.resume = true;
  s.frames += 32 * 2 * 2;
  reports.clear();
  train_policy(houses, episodes, sensors, s, hooks);
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports.front().update, 31);
  EXPECT_EQ(reports.front().phase, "ppo");
  EXPECT_EQ(reports.front().resumed_frames, 32 * 2 * 30);
  EXPECT_EQ(reports.front().expert_agreement, 0) << "PPO has no expert";
  EXPECT_TRUE(std::isfinite(reports.back().policy_loss));

  // Resumed once more with its budget spent: it trains nothing, and its report says so.
  reports.clear();
  const PolicyUpdateReport finished = train_policy(houses, episodes, sensors, s, hooks);
  EXPECT_TRUE(reports.empty());
  EXPECT_TRUE(finished.phase.empty());
  EXPECT_EQ(finished.update, 32);
  EXPECT_EQ(finished.frames, s.frames);
  EXPECT_EQ(finished.resumed_frames, s.frames);

  // The trained file drives the point-goal presets' navigator.
  AgentOptions agent("gtpoint+pointnav", "policy");
  agent.policy = s.out;
  EXPECT_NO_THROW(check_agent_options(agent));
  Env env(houses.get(episodes[0].scene_id));
  env.reset(episodes[0]);
  auto navigator = make_agent(agent, env.ground_truth(), 1);
  Observation o = blank_observation(64);
  navigator->reset(o);
  const Action a = navigator->act(o);
  EXPECT_GE(static_cast<int>(a), 0);
  EXPECT_LT(static_cast<int>(a), 4);
}

// Fine-tuning (--finetune-on): a point-goal policy starts from --init and walks to the
// points a RoomNav preset predicts (here the oracle of the ground-truth point), for the
// room's reward; the trained file drives that preset's navigator.
TEST(PolicyTraining, FineTuningStartsFromItsPolicyAndDrivesThePresetsNavigator) {
  const fs::path dir = testing::scratch_dir("policy-finetune");
  const HouseSet houses(testing::write_plans("policy-ft-houses", {testing::three_room_plan()}));
  const std::vector<Episode> episodes = generate_episodes(houses, houses.ids(), 2, 3);
  ASSERT_FALSE(episodes.empty());
  const SensorFactory sensors = embree_sensors(64);
  policy::Net start(small_config("pointnav"));
  const std::string init = (dir / "start.pt").string();
  policy::save(start, init);

  PolicyTrainSettings s = tiny_run(dir / "tuned.pt");
  s.init = init;
  s.finetune_on = "gtpoint+pointnav";
  s.frames = 32 * 2 * 3;
  std::vector<PolicyUpdateReport> reports;
  PolicyTrainHooks hooks;
  hooks.update_done = [&](const PolicyUpdateReport& r) { reports.push_back(r); };
  train_policy(houses, episodes, sensors, s, hooks);
  ASSERT_EQ(reports.size(), 3u);
  EXPECT_EQ(reports.back().phase, "ppo");
  EXPECT_TRUE(std::isfinite(reports.back().value_loss));
  // The init's net, not the settings' default sizes.
  const policy::Net tuned = policy::load(s.out);
  EXPECT_EQ(tuned->config().width, 8);
  EXPECT_EQ(tuned->config().hidden, 32);
  AgentOptions agent("gtpoint+pointnav", "policy");
  agent.policy = s.out;
  EXPECT_NO_THROW(check_agent_options(agent));

  // Only point-predicting presets, and only point-goal policies.
  s.finetune_on = "vanilla-policy";
  EXPECT_THROW(train_policy(houses, episodes, sensors, s), UsageError);
  s.finetune_on = "gtpoint+pointnav";
  s.task = "roomnav";
  EXPECT_THROW(train_policy(houses, episodes, sensors, s), UsageError);
}

TEST(PolicyTraining, BadSettingsAreUsageErrors) {
  const HouseSet houses(testing::write_plans("policy-bad", {testing::two_room_plan()}));
  const std::vector<Episode> episodes = generate_episodes(houses, houses.ids(), 1, 1);
  PolicyTrainSettings s;
  s.out = testing::scratch_dir("policy-bad-out") + "/p.pt";
  const SensorFactory none = [](const House&) { return std::unique_ptr<Sensors>(); };
  s.envs = 3;  // not a multiple of 2 minibatches
  EXPECT_THROW(train_policy(houses, episodes, none, s), UsageError);
  s.envs = 4;
  s.task = "pointnav";
  s.maps = "gt";
  EXPECT_THROW(train_policy(houses, episodes, none, s), UsageError);
  s.maps = "none";
  s.task = "walk";
  EXPECT_THROW(train_policy(houses, episodes, none, s), UsageError);
}

}  // namespace
}  // namespace unscene
