// RunRecorder, the writer of runs whose agent unscene does not drive: what it writes is what
// `unscene run` writes for the same steps, and records carry an agent's scalars.
#include <gtest/gtest.h>

#include "agent/presets.h"
#include "sim/env.h"
#include "sim/error.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/record.h"
#include "viewer/run/recorder.h"
#include "viewer/video/composer.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

TEST(Recorder, AnAgentDrivenOutsideTheRunDriverWritesTheRunThatUnsceneRunWrites) {
  const fs::path root = testing::scratch_dir("recorder");
  const fs::path houses_dir = testing::golden_house_with_episodes(root, 3, 5);
  const fs::path episodes_file = root / "episodes.json.gz";
  RunConfig c;
  c.houses = houses_dir;
  c.episodes = episodes_file;
  c.out = root / "by-run";
  c.agent = AgentOptions("gtpoint+pointnav", "oracle");
  c.renderer = "none";
  c.progress = false;
  run_episodes(c);

  // The same preset stepped by hand, as a Python loop would, with the run's episode seeds.
  RecorderOptions o;
  o.out = root / "by-recorder";
  o.houses = houses_dir;
  o.agent = "gtpoint+pointnav";
  o.nav = "oracle";
  o.episodes = episodes_file.string();
  RunRecorder recorder(o);
  const HouseSet houses(houses_dir);
  const std::vector<Episode> episodes = load_episodes(episodes_file);
  for (const Episode& e : episodes) {
    const House& house = houses.get(e.scene_id);
    Env env(house);
    Observation obs = env.reset(e);
    auto agent = make_agent(c.agent, env.ground_truth(), 0);
    agent->reset(obs);
    recorder.start_episode(house, env);
    while (!env.done()) {
      const Action action = agent->act(obs);
      const AgentDebug debug = agent->debug();
      obs = env.step(action);
      recorder.log_step(action, debug);
    }
    recorder.end_episode();
  }
  const RunSummary summary = recorder.close();
  EXPECT_EQ(summary.episodes, 3);
  EXPECT_GT(summary.success, 0);

  EXPECT_EQ(read_file(o.out / "metrics.jsonl"), read_file(c.out / "metrics.jsonl"));
  for (const Episode& e : episodes)
    for (const char* file : {"steps.jsonl", "metrics.json"})
      EXPECT_EQ(read_file(o.out / "episodes" / e.episode_id / file),
                read_file(c.out / "episodes" / e.episode_id / file))
          << e.episode_id << " " << file;
  EXPECT_EQ(run_houses_dir(o.out), fs::absolute(houses_dir).string());
  EXPECT_EQ(run_preset(o.out), "gtpoint+pointnav");
}

TEST(Recorder, ScalarsRoundTripAndBadOnesAreRefusedNamingTheLine) {
  StepRecord step;
  step.scalars = {{"value", 0.25}, {"p_stop", -3.5}};
  const std::vector<StepRecord> steps = parse_steps(steps_to_jsonl({step}), "steps.jsonl");
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_EQ(steps[0].scalars, step.scalars);
  // A step without scalars writes no field: records of built-in agents are unchanged.
  EXPECT_EQ(steps_to_jsonl({StepRecord{}}).find("scalars"), std::string::npos);

  const std::string good = steps_to_jsonl({StepRecord{}});
  const std::string line = good.substr(0, good.size() - 2);  // without "}\n"
  for (const char* bad :
       {R"("scalars": [1, 2])", R"("scalars": {"x": "high"})", R"("scalars": {"": 1})"}) {
    try {
      parse_steps(line + ", " + bad + "}\n", "steps.jsonl");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("steps.jsonl:1: ", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find("scalars"), std::string::npos) << e.what();
    }
  }
}

TEST(Recorder, PlansRoundTripAndThePlannerLayerDrawsThemUnlessTurnedOff) {
  StepRecord step;
  step.plan = {Vec3(1, 0.01, 2), Vec3(1.5, 0.01, 2.5), Vec3(2, 0.01, 3)};
  step.waypoint = Vec3(1.5, 0.01, 2.5);
  const std::vector<StepRecord> back = parse_steps(steps_to_jsonl({step}), "steps.jsonl");
  ASSERT_EQ(back[0].plan.size(), 3u);
  EXPECT_TRUE(back[0].plan[2].isApprox(step.plan[2]));
  StepRecord long_plan;
  long_plan.plan.assign(kMaxPlanPoints + 1, Vec3(1, 0, 1));
  EXPECT_THROW(parse_steps(steps_to_jsonl({long_plan}), "steps.jsonl"), Error);

  // A recorded episode with a plan at step 3: drawn on both maps, or not at all.
  const fs::path root = testing::scratch_dir("recorder-plan");
  const fs::path houses_dir = testing::golden_house_with_episodes(root, 1, 5);
  const HouseSet houses(houses_dir);
  const Episode e = load_episodes(root / "episodes.json.gz").front();
  const House& house = houses.get(e.scene_id);
  Env env(house);
  env.reset(e);
  EpisodeRecorder recorder(house, env);
  for (int t = 0; t < 5; ++t) {
    env.step(Action::turn_left);
    AgentDebug debug;
    if (t == 2) debug.plan = {{0, 0}, {1, 0}, {1, 1}}, debug.waypoint = Eigen::Vector2d(1, 0);
    recorder.record(debug);
  }
  const EpisodeRecord record = recorder.finish();
  ASSERT_EQ(record.steps[3].plan.size(), 3u);
  Composer with(house, record);
  const FrameDescription f = with.describe(3);
  EXPECT_TRUE(f.marker("waypoint"));
  EXPECT_TRUE(f.marker("ego_waypoint"));
  EXPECT_FALSE(with.describe(1).marker("waypoint"));  // no plan at that step
  ComposerSettings off;
  off.planner = false;
  Composer without(house, record, off);
  EXPECT_FALSE(without.describe(3).marker("waypoint"));
  EXPECT_LT(without.describe(3).lines.size(), f.lines.size());
}

TEST(Recorder, RefusesADirectoryThatHoldsFilesAndMarksAnUnclosedRunFailed) {
  const fs::path root = testing::scratch_dir("recorder-refuses");
  const fs::path houses_dir = testing::golden_house_with_episodes(root, 1, 5);
  RecorderOptions o;
  o.out = root / "run";
  o.houses = houses_dir;
  { RunRecorder unclosed(o); }
  EXPECT_NE(read_file(o.out / "run.json").find("\"failed\""), std::string::npos);
  EXPECT_THROW(RunRecorder again(o), Error);
  o.config_json = "[1]";
  o.overwrite = true;
  EXPECT_THROW(RunRecorder not_an_object(o), Error);
}

}  // namespace
}  // namespace unscene
