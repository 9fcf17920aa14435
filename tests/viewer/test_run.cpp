// The run driver in process: oracle and random scores, thread-count and resume invariance.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sim/episode_generator.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

class RunTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<HousePlan> plans;
    for (int i = 0; i < 20; ++i) plans.push_back(generate_house(Split::val, 21, i));
    houses_ = new std::string(testing::write_plans("run", plans));
    const HouseSet houses(*houses_);
    runs_ = new std::string(testing::scratch_dir("runs"));
    episodes_ = new std::string((fs::path(*runs_) / "val.json.gz").string());
    save_episodes(generate_episodes(houses, houses.ids(), 200, 1), *episodes_);
  }
  static void TearDownTestSuite() {
    delete houses_;
    delete episodes_;
    delete runs_;
  }

  static RunConfig config(const std::string& agent, const std::string& out, int threads,
                          int max_episodes = -1) {
    RunConfig c;
    c.houses = *houses_;
    c.episodes = *episodes_;
    c.out = fs::path(*runs_) / out;
    c.agent.preset = agent;
    c.agent.nav = "oracle";
    c.threads = threads;
    c.max_episodes = max_episodes;
    c.seed = 3;
    c.progress = false;
    return c;
  }
  static RunSummary run(const RunConfig& c, bool clean = true) {
    if (clean) fs::remove_all(c.out);
    return run_episodes(c);
  }

  static std::string* houses_;
  static std::string* episodes_;
  static std::string* runs_;
};
std::string* RunTest::runs_ = nullptr;
std::string* RunTest::houses_ = nullptr;
std::string* RunTest::episodes_ = nullptr;

TEST_F(RunTest, OracleSucceedsOnHeldOutHouses) {
  const RunSummary s = run(config("shortest-path", "oracle", 2));
  EXPECT_EQ(s.episodes, 200);
  EXPECT_GE(s.success, 0.98);
  EXPECT_GE(s.spl, 0.95);
  const auto summary =
      nlohmann::json::parse(read_file(config("shortest-path", "oracle", 2).out / "summary.json"));
  EXPECT_EQ(summary["episodes"], 200);
  EXPECT_TRUE(summary["per_target"].contains("bathroom"));
}

TEST_F(RunTest, GroundTruthPointWithOracleNavigator) {
  const RunSummary s = run(config("gtpoint+pointnav", "gtpoint", 2));
  EXPECT_GE(s.success, 0.95);
}

TEST_F(RunTest, RandomScoresNearZero) {
  const RunSummary s = run(config("random", "random", 2));
  EXPECT_LT(s.spl, 0.05);
  EXPECT_EQ(s.outcomes[static_cast<int>(Outcome::timeout)], 0);  // it always stops at 60
}

TEST_F(RunTest, OutputsDoNotDependOnTheThreadCount) {
  const RunConfig one = config("random", "threads1", 1, 40),
                  two = config("random", "threads2", 2, 40);
  run(one);
  run(two);
  for (const char* file : {"metrics.jsonl", "summary.json", "summary.md", "episodes/7/steps.jsonl"})
    EXPECT_EQ(read_file(one.out / file), read_file(two.out / file)) << file;
  EXPECT_NE(read_file(one.out / "run.json"), "");
  int lines = 0;
  for (char ch : read_file(one.out / "metrics.jsonl")) lines += ch == '\n';
  EXPECT_EQ(lines, 40);
}

TEST_F(RunTest, ResumeSkipsFinishedEpisodesAndEndsTheSame) {
  const RunConfig full = config("random", "resume-full", 2, 30);
  run(full);
  RunConfig cut = config("random", "resume-cut", 2, 30);
  run(cut);
  // As if killed: the summaries never written, some episodes not done, one half-written.
  for (const char* file : {"metrics.jsonl", "summary.json", "summary.md"})
    fs::remove(cut.out / file);
  for (int i = 10; i < 20; ++i) fs::remove_all(cut.out / "episodes" / std::to_string(i));
  write_file_atomic(cut.out / "episodes" / "3" / "metrics.json", "{\"episode_id\": \"3\", \"succ");
  cut.resume = true;
  run(cut, false);
  EXPECT_EQ(read_file(cut.out / "metrics.jsonl"), read_file(full.out / "metrics.jsonl"));
  EXPECT_EQ(read_file(cut.out / "summary.json"), read_file(full.out / "summary.json"));
  const auto info = nlohmann::json::parse(read_file(cut.out / "run.json"));
  EXPECT_EQ(info["timing"]["episodes_resumed"], 19);
}

}  // namespace
}  // namespace unscene
