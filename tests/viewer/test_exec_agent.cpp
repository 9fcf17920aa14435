// Agents in any language (`--agent exec:COMMAND`, docs/agents.md): a Python agent runs whole
// episodes and its debug fields are recorded; an agent that crashes, hangs, prints garbage or
// names an unknown action ends its episode as `agent_error`, the error in the record, and the
// run completes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kPython = "/usr/bin/python3";

std::string agent(const std::string& script, const std::string& args = "") {
  return "'exec:" + kPython + " " + UNSCENE_TEST_DATA + "/agents/" + script + args + "'";
}

std::vector<json> metrics_lines(const fs::path& run) {
  std::vector<json> lines;
  const std::string text = read_file(run / "metrics.jsonl");
  for (size_t at = 0; at < text.size();) {
    const size_t end = text.find('\n', at);
    lines.push_back(json::parse(text.substr(at, end - at)));
    at = end + 1;
  }
  return lines;
}

class ExecAgentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("exec-agent"));
    houses_ = new fs::path(testing::golden_house_with_episodes(*root_, 20, 6));
  }
  static void TearDownTestSuite() {
    delete root_;
    delete houses_;
  }
  static testing::CommandOutcome run(const std::string& agent_spec, const std::string& out,
                                     const std::string& extra = "") {
    return testing::run_unscene("run --houses " + houses_->string() + " --episodes " +
                                (*root_ / "episodes.json.gz").string() + " --agent " + agent_spec +
                                " --resolution 64 --out " + (*root_ / out).string() + " " + extra);
  }
  static fs::path* root_;
  static fs::path* houses_;
};
fs::path* ExecAgentTest::root_ = nullptr;
fs::path* ExecAgentTest::houses_ = nullptr;

TEST_F(ExecAgentTest, APythonAgentRunsTwentyEpisodesAndItsPointsAreRecorded) {
  const auto outcome = run(agent("walker.py"), "walker", "--threads 2");
  ASSERT_EQ(outcome.status, 0) << outcome.output;
  const auto lines = metrics_lines(*root_ / "walker");
  ASSERT_EQ(lines.size(), 20u);
  for (const json& m : lines) {
    EXPECT_NE(m["outcome"], "agent_error") << m.dump();
    EXPECT_FALSE(m.contains("error"));
    EXPECT_LE(m["steps"].get<int>(), 41);  // it stops after 40 steps
    EXPECT_TRUE(m["called_stop"].get<bool>() || m["steps"].get<int>() < 41) << m.dump();
  }
  // Its predicted point (2 m ahead of where it stands) is recorded at every step.
  const std::string id = lines[0]["episode_id"];
  const std::string steps = read_file(*root_ / "walker" / "episodes" / id / "steps.jsonl");
  const json first = json::parse(steps.substr(0, steps.find('\n')));
  ASSERT_TRUE(first["predicted_point"].is_array()) << first.dump();
  const json run = json::parse(read_file(*root_ / "walker" / "run.json"));
  EXPECT_EQ(run["binding"]["nav"], "none");
  EXPECT_EQ(run["binding"]["agent"].get<std::string>().rfind("exec:", 0), 0u);
}

// The C++ agent of docs/agents.md walks as the Python one does, to the same episodes.
TEST_F(ExecAgentTest, TheCppExampleAgentWalksLikeThePythonOne) {
  const auto outcome =
      run(std::string("'exec:") + UNSCENE_WALKER_AGENT + "'", "walker-cpp", "--max-episodes 5");
  ASSERT_EQ(outcome.status, 0) << outcome.output;
  const auto py = run(agent("walker.py"), "walker-python", "--max-episodes 5");
  ASSERT_EQ(py.status, 0) << py.output;
  const auto cpp = metrics_lines(*root_ / "walker-cpp");
  const auto python = metrics_lines(*root_ / "walker-python");
  ASSERT_EQ(cpp.size(), 5u);
  for (size_t i = 0; i < cpp.size(); ++i) {
    EXPECT_EQ(cpp[i]["steps"], python[i]["steps"]) << i;
    EXPECT_EQ(cpp[i]["outcome"], python[i]["outcome"]) << i;
    EXPECT_EQ(cpp[i]["path_length"], python[i]["path_length"]) << i;
  }
}

TEST_F(ExecAgentTest, AgentsThatFailEndTheirEpisodesAsAgentErrorsAndTheRunCompletes) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"crash", "the agent exited (exit status 3) before replying"},
      {"hang", "the agent did not reply within the timeout"},
      {"garbage", "a reply that is not JSON: 'hello, I am not JSON'"},
      {"bad-action", "unknown action \"FLY\""}};
  for (const auto& [mode, message] : cases) {
    const std::string out = "faulty-" + mode;
    // A short timeout where the agent hangs, a long one elsewhere: a loaded machine may take
    // more than a second to start Python, and that is not the failure under test.
    const std::string timeout = mode == "hang" ? "2" : "60";
    const auto outcome = run(agent("faulty.py", " " + mode + " 4"), out,
                             "--max-episodes 3 --agent-timeout " + timeout);
    ASSERT_EQ(outcome.status, 0) << mode << ": " << outcome.output;
    const auto lines = metrics_lines(*root_ / out);
    ASSERT_EQ(lines.size(), 3u) << mode;
    for (const json& m : lines) {
      EXPECT_EQ(m["outcome"], "agent_error") << mode << ": " << m.dump();
      EXPECT_EQ(m["steps"], 4) << mode;
      const std::string error = m.value("error", "");
      EXPECT_EQ(error.rfind("at step 4: ", 0), 0u) << error;
      EXPECT_NE(error.find(message), std::string::npos) << mode << ": " << error;
    }
    const json summary = json::parse(read_file(*root_ / out / "summary.json"));
    EXPECT_EQ(summary["outcomes"]["agent_error"], 3) << mode;
    // The record renders, its error on the final frame's panel.
    const auto rendered = testing::run_unscene("render " + (*root_ / out).string() + " --episode " +
                                               lines[0]["episode_id"].get<std::string>() +
                                               " --out " + (*root_ / (out + "-video")).string());
    EXPECT_EQ(rendered.status, 0) << rendered.output;
  }
}

TEST_F(ExecAgentTest, AnEmptyCommandOrTimeoutIsAUsageError) {
  EXPECT_EQ(run("exec:", "empty").status, 2);
  const auto zero = run(agent("walker.py"), "zero", "--agent-timeout 0");
  EXPECT_EQ(zero.status, 2);
  EXPECT_NE(zero.output.find("--agent-timeout"), std::string::npos) << zero.output;
  // eval checks it too, before any run.
  const auto eval = testing::run_unscene("eval --houses " + houses_->string() + " --episodes " +
                                         (*root_ / "episodes.json.gz").string() +
                                         " --presets random," + agent("walker.py") +
                                         " --agent-timeout -1 --out " + (*root_ / "eval").string());
  EXPECT_EQ(eval.status, 2) << eval.output;
  EXPECT_NE(eval.output.find("--agent-timeout"), std::string::npos) << eval.output;
  EXPECT_FALSE(fs::exists(*root_ / "eval" / "runs"));
}

}  // namespace
}  // namespace unscene
