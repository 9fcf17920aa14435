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
