// Runs shared out over processes: shards merged with `unscene merge`, and MPI ranks under
// mpirun, each give the bytes one process writes (but run.json's timings and command); a
// merge refuses shards that are missing, doubled, of another configuration or overlapping;
// a run whose ranks died resumes with any number of ranks.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

class ScaleTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<HousePlan> plans;
    for (int i = 0; i < 4; ++i) plans.push_back(generate_house(Split::val, 31, i));
    houses_ = new fs::path(testing::write_plans("scale", plans));
    root_ = new fs::path(testing::scratch_dir("scale"));
    const HouseSet houses(*houses_);
    save_episodes(generate_episodes(houses, houses.ids(), 12, 2), *root_ / "episodes.json.gz");
    single_ = new fs::path(*root_ / "single");
    run_episodes(config("single"));
  }
  static void TearDownTestSuite() {
    delete houses_;
    delete root_;
    delete single_;
  }

  static RunConfig config(const std::string& out, int shard_index = 0, int shard_count = 1) {
    RunConfig c;
    c.houses = *houses_;
    c.episodes = *root_ / "episodes.json.gz";
    c.out = *root_ / out;
    c.agent.preset = "shortest-path";
    c.seed = 4;
    c.shard_index = shard_index;
    c.shard_count = shard_count;
    c.progress = false;
    fs::remove_all(c.out);
    return c;
  }

  // Every file of a run directory but run.json, by path below it.
  static std::map<std::string, std::string> files(const fs::path& run) {
    std::map<std::string, std::string> out;
    for (const auto& entry : fs::recursive_directory_iterator(run))
      if (entry.is_regular_file() && entry.path().filename() != "run.json")
        out[fs::relative(entry.path(), run).string()] = read_file(entry.path());
    return out;
  }
  static json binding(const fs::path& run) {
    return json::parse(read_file(run / "run.json"))["binding"];
  }
  // The houses a run's episodes are in.
  static std::set<std::string> houses_of(const fs::path& run) {
    std::set<std::string> ids;
    for (const auto& entry : fs::directory_iterator(run / "episodes"))
      ids.insert(
          json::parse(read_file(entry.path() / "metrics.json"))["scene_id"].get<std::string>());
    return ids;
  }

  static fs::path* houses_;
  static fs::path* root_;
  static fs::path* single_;
};
fs::path* ScaleTest::houses_ = nullptr;
fs::path* ScaleTest::root_ = nullptr;
fs::path* ScaleTest::single_ = nullptr;

TEST_F(ScaleTest, ShardsMergeIntoTheRunOneProcessWrites) {
  const auto expected = files(*single_);
  ASSERT_EQ(expected.count("metrics.jsonl"), 1u);
  std::vector<fs::path> shards;
  std::set<std::string> seen_houses;
  for (int i = 0; i < 3; ++i) {
    const RunConfig c = config("shard" + std::to_string(i), i, 3);
    // An equal share, grouped by house: 4 of the 12 episodes in at most 2 of the 4 houses.
    EXPECT_EQ(run_episodes(c).episodes, 4);
    const std::set<std::string> houses = houses_of(c.out);
    EXPECT_LE(houses.size(), 2u);
    seen_houses.insert(houses.begin(), houses.end());
    shards.push_back(c.out);
  }
  EXPECT_EQ(seen_houses.size(), 4u);
  const fs::path merged = *root_ / "merged";
  fs::remove_all(merged);
  const RunSummary s = merge_runs({shards[2], shards[0], shards[1]}, merged);
  EXPECT_EQ(s.episodes, 12);
  EXPECT_EQ(files(merged), expected);
  EXPECT_EQ(binding(merged), binding(*single_));
  // The merged run is an ordinary one: it resumes with nothing left to run.
  RunConfig again = config("unused");
  again.out = merged;
  again.resume = true;
  EXPECT_EQ(run_episodes(again).episodes, 12);
  EXPECT_EQ(files(merged), expected);
}

TEST_F(ScaleTest, MergeRefusesMissingDoubledForeignAndOverlappingShards) {
  std::vector<fs::path> shards;
  for (int i = 0; i < 2; ++i) {
    const RunConfig c = config("part" + std::to_string(i), i, 2);
    run_episodes(c);
    shards.push_back(c.out);
  }
  RunConfig other = config("other1", 1, 2);
  other.seed = 5;
  run_episodes(other);
  const fs::path out = *root_ / "refused";
  auto refusal = [&](const std::vector<fs::path>& given) {
    fs::remove_all(out);
    try {
      merge_runs(given, out);
    } catch (const Error& e) {
      EXPECT_FALSE(fs::exists(out)) << "a refused merge wrote " << out;
      return std::string(e.what());
    }
    return std::string("merged");
  };
  EXPECT_NE(refusal({shards[0]}).find("shard 1/2 is missing"), std::string::npos);
  EXPECT_NE(refusal({shards[0], shards[0], shards[1]}).find("are both shard 0/2"),
            std::string::npos);
  EXPECT_NE(refusal({shards[0], other.out}).find("another configuration"), std::string::npos);
  EXPECT_NE(refusal({shards[0], other.out}).find("seed is '5' there"), std::string::npos);
  EXPECT_NE(refusal({*single_, shards[1]}).find("not a shard"), std::string::npos);
  // An episode copied into the other shard: the shards overlap.
  const fs::path stray = *fs::directory_iterator(shards[1] / "episodes");
  fs::copy(stray, shards[0] / "episodes" / stray.filename(), fs::copy_options::recursive);
  EXPECT_NE(refusal({shards[0], shards[1]}).find("shards overlap"), std::string::npos);
  fs::remove_all(shards[0] / "episodes" / stray.filename());
  EXPECT_EQ(refusal({shards[0], shards[1]}), "merged");
  EXPECT_EQ(files(out), files(*single_));
  // Nothing is merged over an existing run.
  EXPECT_THROW(merge_runs({shards[0], shards[1]}, *single_), Error);
}

// mpirun from Open MPI, allowed to run as root (CI's containers) and to start more ranks
// than there are cores; empty when this machine or build has no MPI.
std::string mpirun(int ranks) {
  if (testing::run_shell("command -v mpirun > /dev/null 2>&1").status != 0) return "";
  return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np " +
         std::to_string(ranks) + " --oversubscribe " + UNSCENE_BINARY;
}

TEST_F(ScaleTest, MpiRanksWriteTheRunOneProcessWritesAndResumeWithAnyCount) {
  if (mpirun(2).empty()) GTEST_SKIP() << "no mpirun on this machine";
  const RunConfig c = config("ranks");
  const std::string args = " run --houses " + houses_->string() + " --episodes " +
                           c.episodes.string() + " --agent shortest-path --seed 4 --out " +
                           c.out.string() + " 2>&1";
  const auto two = testing::run_shell(mpirun(2) + args);
  if (two.output.find("built without MPI") != std::string::npos)
    GTEST_SKIP() << "this unscene was built without MPI";
  ASSERT_EQ(two.status, 0) << two.output;
  const auto expected = files(*single_);
  EXPECT_EQ(files(c.out), expected);
  EXPECT_EQ(binding(c.out), binding(*single_));
  EXPECT_EQ(json::parse(read_file(c.out / "run.json"))["config"]["ranks"], 2);

  // Ranks killed part way leave finished episodes and no summaries; any count finishes it.
  for (const int ranks : {2, 1, 3}) {
    int removed = 0;
    for (const auto& entry : fs::directory_iterator(c.out / "episodes"))
      if (removed++ % 3 == 0) fs::remove_all(entry.path());
    for (const char* name : {"metrics.jsonl", "summary.json", "summary.md"})
      fs::remove(c.out / name);
    const auto resumed = testing::run_shell(
        (ranks == 1 ? std::string(UNSCENE_BINARY) : mpirun(ranks)) + args + " --resume");
    ASSERT_EQ(resumed.status, 0) << resumed.output;
    EXPECT_EQ(files(c.out), expected) << ranks << " ranks";
    const json timing = json::parse(read_file(c.out / "run.json"))["timing"];
    EXPECT_EQ(timing["episodes_run"], 4) << ranks << " ranks";
    EXPECT_EQ(timing["episodes_resumed"], 8) << ranks << " ranks";
  }

  // A refusal made by rank 0 is reported once, and no rank is left waiting.
  const auto refused =
      testing::run_shell(mpirun(2) + " run --houses " + houses_->string() + " --episodes " +
                         c.episodes.string() + " --agent random --out " + c.out.string() + " 2>&1");
  EXPECT_NE(refused.status, 0);
  const std::string line = "holds a run of another configuration";
  const size_t first = refused.output.find(line);
  EXPECT_NE(first, std::string::npos) << refused.output;
  EXPECT_EQ(refused.output.find(line, first + 1), std::string::npos) << refused.output;
}

// Starts `mpirun -np RANKS unscene ARGS...` as our child, its output discarded.
pid_t start_mpirun(int ranks, const std::vector<std::string>& args) {
  std::vector<std::string> text = {"mpirun", "-np", std::to_string(ranks), "--oversubscribe",
                                   UNSCENE_BINARY};
  text.insert(text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : text) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execvp("mpirun", argv.data());
    ::_exit(127);
  }
  return pid;
}

// The processes whose parent is `pid` (mpirun's ranks).
std::vector<pid_t> children_of(pid_t pid) {
  std::vector<pid_t> children;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string stat;
    try {
      stat = read_file(entry.path() / "stat");
    } catch (const std::exception&) {
      continue;  // gone meanwhile
    }
    // pid (comm) state ppid ...: comm may hold spaces, so read after its closing parenthesis.
    std::istringstream rest(stat.substr(stat.rfind(')') + 1));
    std::string state;
    pid_t parent = 0;
    rest >> state >> parent;
    if (parent == pid) children.push_back(std::stoi(name));
  }
  return children;
}

TEST_F(ScaleTest, ARankKilledMidRunLeavesItsEpisodesAndAResumeFinishesTheRun) {
  if (mpirun(2).empty()) GTEST_SKIP() << "no mpirun on this machine";
  const RunConfig c = config("killed");
  const std::vector<std::string> args = {
      "run",     "--houses",      houses_->string(), "--episodes", c.episodes.string(),
      "--agent", "shortest-path", "--seed",          "4",          "--video",
      "--out",   c.out.string()};
  const pid_t launcher = start_mpirun(2, args);
  auto finished = [&] {
    int n = 0;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(c.out / "episodes", ec))
      n += fs::exists(entry.path() / "metrics.json") ? 1 : 0;
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (finished() < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::vector<pid_t> ranks = children_of(launcher);
  ASSERT_EQ(ranks.size(), 2u) << "mpirun's ranks not found";
  ::kill(ranks.back(), SIGKILL);
  int status = 0;
  ::waitpid(launcher, &status, 0);
  ASSERT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the run ended before the kill";
  // mpirun may end before the ranks it told to stop: the job is over once they are gone.
  for (pid_t rank : ranks)
    while (::kill(rank, 0) == 0 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const int survived = finished();
  EXPECT_GE(survived, 2);
  EXPECT_LT(survived, 12) << "every episode had finished: nothing was killed";
  EXPECT_FALSE(fs::exists(c.out / "metrics.jsonl"));

  std::vector<std::string> resume = args;
  resume.push_back("--resume");
  const pid_t again = start_mpirun(2, resume);
  ::waitpid(again, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  auto without_videos = [](std::map<std::string, std::string> files) {
    for (auto it = files.begin(); it != files.end();)
      it = it->first.find("video.mp4") != std::string::npos ? files.erase(it) : std::next(it);
    return files;
  };
  const auto resumed = files(c.out);
  EXPECT_EQ(without_videos(resumed), files(*single_));
  int videos = 0;
  for (const auto& [name, bytes] : resumed) {
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name << " was left behind";
    videos += name.size() > 9 && name.compare(name.size() - 9, 9, "video.mp4") == 0;
  }
  EXPECT_EQ(videos, 12);
  EXPECT_EQ(json::parse(read_file(c.out / "run.json"))["timing"]["episodes_resumed"], survived);
}

TEST_F(ScaleTest, MpiRanksCollectTheDataOneProcessCollects) {
  if (mpirun(2).empty()) GTEST_SKIP() << "no mpirun on this machine";
  const std::string args = " train collect --houses " + houses_->string() +
                           " --split val --episodes 4 --resolution 64 --out ";
  const fs::path one = *root_ / "collect-one", two = *root_ / "collect-two";
  fs::remove_all(one), fs::remove_all(two);
  const auto alone = testing::run_unscene(args.substr(1) + one.string());
  ASSERT_EQ(alone.status, 0) << alone.output;
  const auto ranks = testing::run_shell(mpirun(2) + args + two.string() + " 2>&1");
  if (ranks.output.find("built without MPI") != std::string::npos)
    GTEST_SKIP() << "this unscene was built without MPI";
  ASSERT_EQ(ranks.status, 0) << ranks.output;
  EXPECT_EQ(read_file(two / "trajectories.bin.gz"), read_file(one / "trajectories.bin.gz"));
  // The ranks' part files are gone.
  for (const auto& entry : fs::directory_iterator(*root_))
    EXPECT_EQ(entry.path().filename().string().find("collect-two.rank-"), std::string::npos)
        << entry.path();
}

}  // namespace
}  // namespace unscene
