// Runs the real `unscene` binary: exit codes, one-line errors, byte-identical reruns.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include "agent/presets.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

using Outcome = testing::CommandOutcome;

Outcome run(const std::string& args) { return testing::run_unscene(args); }

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(UNSCENE_TEST_TMP) / "cli" / name;
  fs::remove_all(dir);
  make_directories(dir);
  return dir;
}

TEST(Cli, HousesAreByteIdenticalWhenRunTwice) {
  const fs::path a = scratch("houses_a"), b = scratch("houses_b");
  ASSERT_EQ(run("houses --split val --count 3 --seed 7 --out " + a.string() + " --glb").status, 0);
  ASSERT_EQ(run("houses --split val --count 3 --seed 7 --out " + b.string() + " --glb").status, 0);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(a)) {
    ++files;
    EXPECT_EQ(read_file(entry.path()), read_file(b / entry.path().filename())) << entry.path();
  }
  EXPECT_EQ(files, 6);
  const Outcome stats = run("houses --stats " + a.string());
  EXPECT_EQ(stats.status, 0);
  EXPECT_NE(stats.output.find("living_room"), std::string::npos);
  EXPECT_NE(stats.output.find("target"), std::string::npos);
}

TEST(Cli, BadPlansExitOneWithOneLine) {
  const fs::path dir = scratch("bad_plan");
  write_file_atomic(dir / "broken.house.json", "{\"format\": \"unscene.house\", \"version\": 1");
  const Outcome outcome = run("houses --stats " + dir.string());
  EXPECT_EQ(outcome.status, 1);
  EXPECT_EQ(outcome.output.rfind("unscene: error: ", 0), 0u) << outcome.output;
  EXPECT_NE(outcome.output.find("broken.house.json"), std::string::npos);
  EXPECT_EQ(std::count(outcome.output.begin(), outcome.output.end(), '\n'), 1) << outcome.output;

  const Outcome missing = run("houses --stats " + (dir / "nope").string());
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("not a directory"), std::string::npos);
}

TEST(Cli, BadArgumentsExitTwo) {
  EXPECT_EQ(run("houses --split nonsense --count 1 --out /tmp/x").status, 2);
  EXPECT_EQ(run("houses --count abc").status, 2);
  EXPECT_EQ(run("no-such-command").status, 2);
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("--help").status, 0);
}

TEST(Cli, UnwritableOutputIsAnError) {
  const Outcome outcome = run("houses --split val --count 1 --out /proc/unscene-cannot-write");
  EXPECT_EQ(outcome.status, 1);
  EXPECT_NE(outcome.output.find("/proc/unscene-cannot-write"), std::string::npos);
}

TEST(Cli, FigurePriorsWritesVectorAndRasterDeterministically) {
  const fs::path dir = scratch("figure");
  ASSERT_EQ(run("houses --split val --count 12 --seed 4 --out " + (dir / "houses").string()).status,
            0);
  const std::string cmd = "figure priors --houses " + (dir / "houses").string() + " --out ";
  ASSERT_EQ(run(cmd + (dir / "a").string()).status, 0);
  ASSERT_EQ(run(cmd + (dir / "b").string()).status, 0);
  for (const char* ext : {".pdf", ".svg", ".png"}) {
    const std::string a = read_file(dir / "a" / (std::string("priors") + ext));
    EXPECT_GT(a.size(), 1000u) << ext;
    EXPECT_EQ(a, read_file(dir / "b" / (std::string("priors") + ext))) << ext;
  }
  EXPECT_EQ(read_file(dir / "a" / "priors.pdf").rfind("%PDF", 0), 0u);
  const Outcome missing =
      run("figure priors --houses " + (dir / "none").string() + " --out " + (dir / "c").string());
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none: not a directory"), std::string::npos) << missing.output;
  EXPECT_EQ(std::count(missing.output.begin(), missing.output.end(), '\n'), 1);
}

// `train collect --agent`: a bad preset, share or mapper is a usage error naming it; a good one
// records the agent's episodes in format 4 and says how many it drove.
TEST(Cli, CollectWithAnAgentRecordsItsEpisodesAndRefusesBadOptions) {
  const fs::path dir = scratch("collect-agent");
  const fs::path houses = dir / "houses";
  ASSERT_EQ(run("houses --split train --count 2 --seed 5 --out " + houses.string()).status, 0);
  const std::string collect = "train collect --houses " + houses.string() +
                              " --episodes 3 --resolution 64 --renderer embree --out ";
  const auto refused = [&](const std::string& options, const std::string& why) {
    const Outcome o = run(collect + (dir / "bad").string() + " " + options);
    EXPECT_EQ(o.status, 2) << options;  // a usage error: the message, then where help is
    EXPECT_EQ(o.output.rfind("unscene: usage: " + why, 0), 0u) << o.output;
    EXPECT_FALSE(fs::exists(dir / "bad"));
  };
  refused("--agent nosuch", "unknown agent preset 'nosuch'");
  refused("--agent random --agent-share 1.5", "--agent-share must lie in [0, 1]");
  refused("--point " + default_models_dir() + "/point-nomaps.pt",
          "--models and --point are the --agent's");
  refused("--agent random --mapper " + default_models_dir() + "/mapper-anticipation.pt",
          "--agent random has no mapper");
  const Outcome ok = run(collect + (dir / "data").string() + " --agent random --agent-share 1");
  ASSERT_EQ(ok.status, 0) << ok.output;
  const auto manifest = nlohmann::json::parse(read_file(dir / "data" / "manifest.json"));
  EXPECT_EQ(manifest["format"], "unscene-trajectories/4");
  EXPECT_EQ(manifest["agent"], "random");
  EXPECT_EQ(manifest["agent_episodes"], 3);
}

TEST(Cli, CompletionCardsScoreTheRoomUnderTheAgentForTheModelAndTheReferences) {
  const fs::path dir = scratch("completion-card");
  const fs::path model = dir / "mapper.pt";
  const Outcome o =
      run("train completion --train-houses 3 --val-houses 2 --trajectories 1 "
          "--samples 3 --width 4 --epochs 1 --collect-threads 1 --segmenter " +
          default_models_dir() + "/seg-rgbd.pt --out " + model.string());
  ASSERT_EQ(o.status, 0) << o.output;
  // The line of each row, the card's column and the log's field.
  for (const char* row : {"prior:", "observed_region:", "epoch 1/1"}) {
    const size_t at = o.output.find(row);
    ASSERT_NE(at, std::string::npos) << row;
    EXPECT_NE(o.output.substr(at, o.output.find('\n', at) - at).find("room here precision"),
              std::string::npos)
        << row;
  }
  const std::string card = read_file(dir / "mapper.md");
  EXPECT_NE(card.find("| room here (precision / recall) |"), std::string::npos) << card;
  const auto log = nlohmann::json::parse(read_file(dir / "mapper.pt.log.jsonl"));
  ASSERT_TRUE(log["val"].contains("room_here")) << log.dump();
  for (const char* row : {"val", "prior", "observed_region"}) {
    ASSERT_EQ(log[row]["room_here"].size(), 2u) << row;
    for (const auto& v : log[row]["room_here"]) EXPECT_TRUE(v >= 0 && v <= 100) << log.dump();
  }
}

TEST(Cli, EvalWritesTablesAndARerunReusesItsRuns) {
  const fs::path dir = scratch("eval");
  const fs::path houses = dir / "houses";
  ASSERT_EQ(run("houses --split val --count 2 --seed 5 --out " + houses.string()).status, 0);
  const fs::path episodes = dir / "val.json.gz";
  ASSERT_EQ(run("episodes --houses " + houses.string() + " --split val --count 10 --seed 2 --out " +
                episodes.string())
                .status,
            0);
  const std::string eval = "eval --houses " + houses.string() + " --episodes " + episodes.string() +
                           " --presets random,shortest-path --nav oracle --out " +
                           (dir / "out").string();
  const Outcome first = run(eval);
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string csv = read_file(dir / "out" / "table1.csv");
  const std::string tex = read_file(dir / "out" / "table1.tex");
  EXPECT_EQ(csv.rfind("Model,Episodes,SPL,Success\n", 0), 0u) << csv;
  EXPECT_NE(csv.find("Oracle: shortest path,10,\"0.9"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",\"1.00 [1.00, 1.00]\"\n"), std::string::npos) << csv;
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("Baseline: Random & 10 & 0.00"), std::string::npos) << tex;
  // Neither preset walks to a point, so the caption names no navigator.
  const std::string md = read_file(dir / "out" / "table1.md");
  EXPECT_NE(md.find("over episodes)."), std::string::npos) << md;
  EXPECT_EQ(md.find("--nav"), std::string::npos) << md;
  // Every CSV row of the long table has its nine fields: 2 presets x (all + 5 types).
  const std::string long_csv = read_file(dir / "out" / "table1_long.csv");
  int rows = 0;
  for (size_t at = 0, next; (next = long_csv.find('\n', at)) != std::string::npos;
       at = next + 1, ++rows)
    EXPECT_EQ(std::count(long_csv.begin() + at, long_csv.begin() + next, ','), 8);
  EXPECT_EQ(rows, 1 + 2 * 6);
  // Runs are named by preset and configuration: runs/<preset>-<key>/.
  int shortest_path_runs = 0;
  for (const auto& entry : fs::directory_iterator(dir / "out" / "runs"))
    if (entry.path().filename().string().rfind("shortest-path-", 0) == 0)
      shortest_path_runs += fs::exists(entry.path() / "summary.md");
  EXPECT_EQ(shortest_path_runs, 1);
  // Rerun: the finished runs are reused and the tables are the same bytes.
  const Outcome second = run(eval);
  ASSERT_EQ(second.status, 0) << second.output;
  EXPECT_EQ(read_file(dir / "out" / "table1.csv"), csv);
  EXPECT_EQ(read_file(dir / "out" / "table1.tex"), tex);
  const Outcome bad = run("eval --houses " + houses.string() + " --episodes " + episodes.string() +
                          " --presets random,teleport --out " + (dir / "bad").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("unknown agent preset 'teleport'"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad" / "runs"));
}

}  // namespace
}  // namespace unscene

namespace unscene {
namespace {

TEST(Cli, EpisodesRefuseASplitMismatchAndRunRefusesBadInput) {
  const fs::path houses = scratch("task_houses");
  ASSERT_EQ(run("houses --split train --count 2 --seed 3 --out " + houses.string()).status, 0);
  const fs::path episodes = houses / "val.json.gz";
  const Outcome mismatch = run("episodes --houses " + houses.string() +
                               " --split val --count 5 --out " + episodes.string());
  EXPECT_EQ(mismatch.status, 1);
  EXPECT_NE(mismatch.output.find("records split 'train', not 'val'"), std::string::npos)
      << mismatch.output;
  EXPECT_FALSE(fs::exists(episodes));

  const fs::path train = houses / "train.json.gz";
  ASSERT_EQ(run("episodes --houses " + houses.string() +
                " --split train --count 6 --seed 1 --out " + train.string())
                .status,
            0);
  const Outcome ok = run("run --houses " + houses.string() + " --episodes " + train.string() +
                         " --agent shortest-path --out " + scratch("task_run").string());
  EXPECT_EQ(ok.status, 0) << ok.output;
  EXPECT_NE(ok.output.find("success 1.000"), std::string::npos) << ok.output;
  EXPECT_EQ(run("run --houses " + houses.string() + " --episodes " + train.string() +
                " --agent teleport --out " + (houses / "bad").string())
                .status,
            2);
  const Outcome missing =
      run("run --houses " + houses.string() + " --episodes " + (houses / "none.json.gz").string() +
          " --agent random --out " + (houses / "bad").string());
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none.json.gz: cannot read"), std::string::npos) << missing.output;
  write_file_atomic(houses / "cut.json.gz", read_file(train).substr(0, 40));
  const Outcome cut =
      run("run --houses " + houses.string() + " --episodes " + (houses / "cut.json.gz").string() +
          " --agent random --out " + (houses / "bad").string());
  EXPECT_EQ(cut.status, 1);
  EXPECT_NE(cut.output.find("cut.json.gz: truncated gzip data"), std::string::npos) << cut.output;
}

}  // namespace
}  // namespace unscene

namespace unscene {
namespace {

TEST(Cli, SnapshotWritesFourPicturesAndRefusesBadPoses) {
  const fs::path dir = scratch("snapshot");
  const std::string house = std::string(UNSCENE_TEST_DATA) + "/golden_house.house.json";
  for (const char* renderer : {"gl", "embree"}) {
    const fs::path out = dir / renderer;
    const Outcome ok = run("snapshot --house " + house + " --out " + out.string() +
                           " --resolution 64 --renderer " + renderer);
    EXPECT_EQ(ok.status, 0) << ok.output;
    for (const char* png : {"rgb.png", "depth.png", "topdown.png", "crops.png"})
      EXPECT_GT(fs::file_size(out / png), 100u) << renderer << " " << png;
  }
  const Outcome off =
      run("snapshot --house " + house + " --out " + (dir / "off").string() + " --position 40,0,40");
  EXPECT_EQ(off.status, 1);
  EXPECT_NE(off.output.find("is off the navmesh"), std::string::npos) << off.output;
  EXPECT_EQ(std::count(off.output.begin(), off.output.end(), '\n'), 1);
  EXPECT_EQ(run("snapshot --house " + house + " --out " + (dir / "x").string() + " --resolution 0")
                .status,
            1);
  EXPECT_EQ(
      run("snapshot --house " + house + " --out " + (dir / "x").string() + " --resolution 5000")
          .status,
      1);
  const Outcome unknown =
      run("snapshot --house " + house + " --out " + (dir / "x").string() + " --renderer vulkan");
  EXPECT_EQ(unknown.status, 1);
  EXPECT_NE(unknown.output.find("unknown renderer 'vulkan'"), std::string::npos);
}

// The width and height a PNG file's header gives.
std::pair<int, int> png_size(const fs::path& path) {
  const std::string bytes = read_file(path);
  auto be32 = [&](size_t at) {
    return (static_cast<uint8_t>(bytes[at]) << 24) | (static_cast<uint8_t>(bytes[at + 1]) << 16) |
           (static_cast<uint8_t>(bytes[at + 2]) << 8) | static_cast<uint8_t>(bytes[at + 3]);
  };
  return {static_cast<int>(be32(16)), static_cast<int>(be32(20))};
}

bool one_line_error(const Outcome& o, const std::string& words) {
  return o.status == 1 && o.output.find(words) != std::string::npos &&
         std::count(o.output.begin(), o.output.end(), '\n') == 1;
}

// Two small runs of the same episodes, for the figures drawn from runs; each test has its
// own directory, as ctest runs them in parallel processes.
class FigureCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch(std::string("figures-") +
                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const std::string houses = arg("houses");
    ASSERT_EQ(run("houses --split val --count 2 --seed 5 --out " + houses).status, 0);
    const std::string episodes = arg("val.json.gz");
    ASSERT_EQ(
        run("episodes --houses " + houses + " --split val --count 3 --seed 2 --out " + episodes)
            .status,
        0);
    for (const char* agent : {"shortest-path", "gtpoint+pointnav"}) {
      const Outcome o = run("run --houses " + houses + " --episodes " + episodes + " --agent " +
                            agent + " --nav oracle --max-episodes 2 --out " + arg(agent));
      ASSERT_EQ(o.status, 0) << o.output;
    }
  }
  fs::path path(const std::string& name) const { return dir_ / name; }
  std::string arg(const std::string& name) const { return path(name).string(); }
  fs::path dir_;
};

TEST_F(FigureCli, TrajectoriesDrawEveryRunAndRefuseUnknownEpisodesAndRuns) {
  const std::string runs = "figure trajectories --runs " + arg("shortest-path") + "," +
                           arg("gtpoint+pointnav") + " --episode 0 --out ";
  ASSERT_EQ(run(runs + arg("t1")).status, 0);
  ASSERT_EQ(run(runs + arg("t2")).status, 0);
  for (const char* ext : {".pdf", ".svg", ".png"}) {
    const std::string a = read_file(path("t1") / (std::string("trajectories_0") + ext));
    EXPECT_EQ(a, read_file(path("t2") / (std::string("trajectories_0") + ext))) << ext;
  }
  EXPECT_EQ(png_size(path("t1") / "trajectories_0.png").first, 990);  // 3.3 in at 300 dpi
  // Cairo writes glyphs as outlines, so the legend's labels show as a different drawing.
  const Outcome labelled = run(runs + arg("t3") + " --labels a,bb");
  EXPECT_EQ(labelled.status, 0) << labelled.output;
  EXPECT_NE(read_file(path("t3") / "trajectories_0.svg"),
            read_file(path("t1") / "trajectories_0.svg"));

  EXPECT_TRUE(one_line_error(run("figure trajectories --runs " + arg("shortest-path") +
                                 " --episode 42 --out " + arg("t4")),
                             "no episode '42' (the run has 2: 0, 1)"));
  EXPECT_TRUE(one_line_error(
      run("figure trajectories --runs " + arg("nowhere") + " --episode 0 --out " + arg("t4")),
      "nowhere: not a run directory (no run.json)"));
  EXPECT_EQ(run(runs + arg("t4") + " --labels only-one").status, 2);
  EXPECT_FALSE(fs::exists(path("t4") / "trajectories_0.png"));
}

TEST_F(FigureCli, FrameMatchesTheVideoFrameAndRefusesStepsPastTheEnd) {
  const std::string frame = "figure frame --run " + arg("gtpoint+pointnav") + " --episode 0";
  const Outcome ok = run(frame + " --step 3 --scale 1 --out " + arg("f"));
  ASSERT_EQ(ok.status, 0) << ok.output;
  ASSERT_EQ(
      run("render " + arg("gtpoint+pointnav") + " --episode 0 --frames --out " + arg("r")).status,
      0);
  // The vector still and the video's rasteriser draw the same frame, pixel for pixel but
  // for anti-aliasing and font hinting.
  const cv::Mat still = cv::imread((path("f") / "frame_0_3.png").string(), cv::IMREAD_COLOR);
  const cv::Mat video = cv::imread((path("r") / "frame_0003.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(still.size(), video.size());
  cv::Mat diff;
  cv::absdiff(still, video, diff);
  const cv::Scalar mean = cv::mean(diff);
  EXPECT_LT((mean[0] + mean[1] + mean[2]) / 3, 2.0);
  cv::Mat grey, far;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  cv::threshold(grey, far, 80, 1, cv::THRESH_BINARY);
  EXPECT_LT(cv::countNonZero(far), static_cast<int>(0.01 * still.total()));

  const fs::path record = path("gtpoint+pointnav") / "episodes" / "0" / "steps.jsonl";
  const std::string steps = read_file(record);
  const long count = std::count(steps.begin(), steps.end(), '\n');
  EXPECT_EQ(run(frame + " --step " + std::to_string(count) + " --scale 1 --out " + arg("f")).status,
            0)
      << "the final frame";
  EXPECT_TRUE(
      one_line_error(run(frame + " --step " + std::to_string(count + 1) + " --out " + arg("f")),
                     "has frames 0 .. " + std::to_string(count)));
  EXPECT_TRUE(one_line_error(run("figure frame --run " + arg("gtpoint+pointnav") +
                                 " --episode x --step 0 --out " + arg("f")),
                             "no episode 'x'"));
}

TEST_F(FigureCli, TargetPointAndCropsDrawAHouseAndRefuseOtherHousesEpisodes) {
  const std::string episodes = arg("val.json.gz");
  const std::string first = read_file(path("shortest-path") / "episodes" / "0" / "episode.json");
  const std::string house_id = first.substr(first.find("val-5-"), 10);
  const std::string house = (path("houses") / (house_id + ".house.json")).string();
  const std::string other =
      (path("houses") / (house_id == "val-5-0000" ? "val-5-0001" : "val-5-0000")).string() +
      ".house.json";
  const std::string target = "figure target-point --episode 0 --out " + arg("p") + " --house ";
  const Outcome ok = run(target + house + " --episodes " + episodes);
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_GT(fs::file_size(path("p") / "target_point_0.pdf"), 1000u);
  EXPECT_EQ(png_size(path("p") / "target_point_0.png").first, 990);
  EXPECT_EQ(run(target + house + " --run " + arg("shortest-path")).status, 0);
  EXPECT_TRUE(one_line_error(run(target + other + " --episodes " + episodes),
                             "but episode '0' is in house '" + house_id + "'"));
  EXPECT_TRUE(one_line_error(run("figure target-point --episode 7 --out " + arg("p") + " --house " +
                                 house + " --episodes " + episodes),
                             "no episode '7' (the file has 3 episodes"));
  EXPECT_EQ(run(target + house).status, 2);  // neither --episodes nor --run

  const std::string crops = "figure crops --house " + house + " --seed 4 --out ";
  ASSERT_EQ(run(crops + arg("c1")).status, 0);
  ASSERT_EQ(run(crops + arg("c2")).status, 0);
  EXPECT_EQ(read_file(path("c1") / "crops.pdf"), read_file(path("c2") / "crops.pdf"));
  EXPECT_EQ(png_size(path("c1") / "crops.png").first, 2100);  // 7 in at 300 dpi
  EXPECT_TRUE(one_line_error(run(crops + arg("c3") + " --position 90,0,90"), "is off the navmesh"));
}

}  // namespace
}  // namespace unscene

// Issue 15, section 1: a run directory holds one configuration.
namespace unscene {
namespace {

// Houses and episodes of their own for one test (ctest runs tests in parallel processes).
class RunDirCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch(std::string("rundir-") +
                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const Outcome houses = run("houses --split val --count 2 --seed 5 --out " + arg("houses"));
    ASSERT_EQ(houses.status, 0) << houses.output;
    const Outcome episodes = run("episodes --houses " + arg("houses") +
                                 " --split val --count 4 --seed 2 --out " + arg("val.json.gz"));
    ASSERT_EQ(episodes.status, 0) << episodes.output;
  }
  std::string run_cmd(const std::string& out, const std::string& rest) const {
    return "run --houses " + arg("houses") + " --episodes " + arg("val.json.gz") + " --out " + out +
           " " + rest;
  }
  fs::path path(const std::string& name) const { return dir_ / name; }
  std::string arg(const std::string& name) const { return path(name).string(); }
  // The hidden siblings a replacement uses, left behind.
  int leftovers() const {
    int n = 0;
    for (const auto& entry : fs::directory_iterator(dir_))
      n += entry.path().filename().string().rfind(".", 0) == 0;
    return n;
  }
  fs::path dir_;
};

bool one_line(const Outcome& o, int status, const std::string& words) {
  const bool ok = o.status == status && o.output.find(words) != std::string::npos &&
                  std::count(o.output.begin(), o.output.end(), '\n') == 1;
  if (!ok) ADD_FAILURE() << "status " << o.status << ": " << o.output;
  return ok;
}

TEST_F(RunDirCli, AnotherPresetNavOrSeedIsRefusedWithOrWithoutResume) {
  const std::string d = arg("D");
  ASSERT_EQ(run(run_cmd(d, "--agent shortest-path")).status, 0);
  const std::string metrics = read_file(path("D") / "metrics.jsonl");
  const std::string refused = "D: holds a run of another configuration: ";
  EXPECT_TRUE(one_line(run(run_cmd(d, "--agent random --resume")), 1,
                       refused + "agent is 'shortest-path' there, 'random' here"));
  EXPECT_TRUE(one_line(run(run_cmd(d, "--agent random")), 1,
                       refused + "agent is 'shortest-path' there, 'random' here"));
  EXPECT_TRUE(one_line(run(run_cmd(d, "--agent shortest-path --seed 4 --resume")), 1,
                       refused + "seed is '0' there, '4' here"));
  EXPECT_EQ(read_file(path("D") / "metrics.jsonl"), metrics);

  const std::string n = arg("N");
  ASSERT_EQ(run(run_cmd(n, "--agent gtpoint+pointnav --nav oracle --max-episodes 1")).status, 0);
  EXPECT_TRUE(
      one_line(run(run_cmd(n, "--agent gtpoint+pointnav --nav planner --resolution 64 --resume")),
               1, "nav is 'oracle' there, 'planner' here"));
  // Growing --max-episodes or changing --threads is the same configuration: it resumes.
  const Outcome more = run(
      run_cmd(n, "--agent gtpoint+pointnav --nav oracle --max-episodes 2 --threads 2 --resume"));
  EXPECT_EQ(more.status, 0) << more.output;
  const std::string info = read_file(path("N") / "run.json");
  EXPECT_NE(info.find("\"episodes_resumed\": 1"), std::string::npos) << info;
}

// A run made by other code (here: its run.json says so) is not resumed with this build's.
TEST_F(RunDirCli, ARunOfOtherCodeIsRefused) {
  const std::string d = arg("D");
  const std::string oracle = "--agent gtpoint+pointnav --nav oracle --max-episodes 1";
  ASSERT_EQ(run(run_cmd(d, oracle)).status, 0);
  const std::string here = code_sha256();
  ASSERT_EQ(here.size(), 64u);
  std::string info = read_file(path("D") / "run.json");
  const std::string field = "\"code_sha256\": \"" + here + "\"";
  const size_t at = info.find(field);
  ASSERT_NE(at, std::string::npos) << info;
  const std::string other(64, '0');
  info.replace(at, field.size(), "\"code_sha256\": \"" + other + "\"");
  write_file_atomic(path("D") / "run.json", info);
  EXPECT_TRUE(one_line(run(run_cmd(d, oracle + " --resume")), 1,
                       "D: holds a run of another configuration: code_sha256 is '000000000000' "
                       "there, '" +
                           here.substr(0, 12) + "' here"));
}

TEST_F(RunDirCli, ARerunOrForceReplacesTheWholeDirectory) {
  const std::string d = arg("D");
  const std::string oracle = "--agent gtpoint+pointnav --nav oracle --max-episodes 1";
  ASSERT_EQ(run(run_cmd(d, oracle + " --video")).status, 0);
  ASSERT_TRUE(fs::exists(path("D") / "episodes" / "0" / "video.mp4"));
  // The same configuration without --resume runs again from nothing: no old video beside
  // the new steps.
  ASSERT_EQ(run(run_cmd(d, oracle)).status, 0);
  EXPECT_FALSE(fs::exists(path("D") / "episodes" / "0" / "video.mp4"));
  EXPECT_TRUE(fs::exists(path("D") / "episodes" / "0" / "steps.jsonl"));
  // --force replaces a run of another configuration.
  const Outcome forced = run(run_cmd(d, "--agent random --max-episodes 2 --force"));
  ASSERT_EQ(forced.status, 0) << forced.output;
  EXPECT_EQ(run_preset(path("D")), "random");
  const std::string metrics = read_file(path("D") / "metrics.jsonl");
  EXPECT_EQ(std::count(metrics.begin(), metrics.end(), '\n'), 2);
  EXPECT_EQ(metrics.find("\"success\":true"), std::string::npos) << metrics;
  EXPECT_EQ(leftovers(), 0);
  // A forced run that fails before it is complete leaves the old run as it was.
  write_file_atomic(path("bad.json.gz"), read_file(path("val.json.gz")).substr(0, 40));
  const Outcome failed = run("run --houses " + arg("houses") + " --episodes " + arg("bad.json.gz") +
                             " --out " + d + " --agent shortest-path --force");
  EXPECT_EQ(failed.status, 1);
  EXPECT_EQ(read_file(path("D") / "metrics.jsonl"), metrics);
  EXPECT_EQ(leftovers(), 0);
}

TEST_F(RunDirCli, OutMustNotLieAmongOrHoldTheInputs) {
  const std::string random = "--agent random";
  EXPECT_TRUE(one_line(run(run_cmd(arg("houses") + "/run", random)), 1,
                       "lies inside the houses directory"));
  EXPECT_TRUE(one_line(run(run_cmd(arg("houses"), random)), 1, "lies inside the houses directory"));
  EXPECT_TRUE(
      one_line(run(run_cmd(dir_.string(), random + " --force")), 1, "holds the houses directory"));
  EXPECT_TRUE(one_line(run(run_cmd(arg("val.json.gz"), random)), 1, "an input of the run"));
  EXPECT_FALSE(fs::exists(path("houses") / "run"));
  // A directory that is not a run is never written into, --force or not.
  make_directories(path("notes"));
  write_file_atomic(path("notes") / "todo.txt", "keep me");
  EXPECT_TRUE(one_line(run(run_cmd(arg("notes"), random + " --force")), 1,
                       "notes: not empty and not a run directory (no run.json)"));
  EXPECT_EQ(read_file(path("notes") / "todo.txt"), "keep me");
}

TEST_F(RunDirCli, EvalsWithOtherSettingsNeverShareEpisodes) {
  const std::string eval = "eval --houses " + arg("houses") + " --episodes " + arg("val.json.gz") +
                           " --presets gtpoint+pointnav --max-episodes 2 --out " + arg("E");
  ASSERT_EQ(run(eval + " --nav oracle").status, 0);
  const std::string oracle_table = read_file(path("E") / "table1.md");
  const Outcome planner = run(eval + " --nav planner --renderer embree");
  ASSERT_EQ(planner.status, 0) << planner.output;
  std::vector<fs::path> runs;
  for (const auto& entry : fs::directory_iterator(path("E") / "runs")) runs.push_back(entry.path());
  ASSERT_EQ(runs.size(), 2u);
  for (const fs::path& r : runs) {
    const std::string info = read_file(r / "run.json");
    EXPECT_NE(info.find("\"episodes_resumed\": 0"), std::string::npos) << r;
  }
  EXPECT_NE(read_file(path("E") / "table1.md").find("`--nav planner`"), std::string::npos);
  // The same settings again reuse their run.
  ASSERT_EQ(run(eval + " --nav oracle").status, 0);
  EXPECT_EQ(read_file(path("E") / "table1.md"), oracle_table);
}

}  // namespace
}  // namespace unscene

// Issue 15, section 2: plans are validated before any command builds them.
namespace unscene {
namespace {

// `make demo` after an upgrade: the demo replaces its own run left by other code.
TEST(Cli, DemoReplacesItsRunOfOtherCode) {
  const fs::path out = testing::scratch_dir("demo");
  const std::string demo = "demo --out " + out.string() + " --houses 1 --episodes 1 --threads 1";
  ASSERT_EQ(testing::run_unscene(demo).status, 0);
  const fs::path run_json = out / "run-anticipation" / "run.json";
  nlohmann::json run = nlohmann::json::parse(read_file(run_json));
  run["binding"]["code_sha256"] = "0000";
  write_file_atomic(run_json, run.dump(2) + "\n");
  const auto again = testing::run_unscene(demo);
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_NE(nlohmann::json::parse(read_file(run_json))["binding"]["code_sha256"], "0000");
}

TEST(Cli, BadPlansAreRefusedInOneLineByEveryCommand) {
  const fs::path dir = scratch("bad_plans");
  const std::string golden = read_file(std::string(UNSCENE_TEST_DATA) + "/golden_house.house.json");
  using json = nlohmann::ordered_json;
  auto variant = [&](const std::string& name, auto change) {
    json plan = json::parse(golden);
    change(plan);
    const fs::path houses = dir / name;
    make_directories(houses);
    write_file_atomic(houses / (name + ".house.json"), plan.dump(1));
    return houses / (name + ".house.json");
  };
  std::vector<std::pair<fs::path, std::string>> cases = {
      {variant("huge_size",
               [](json& p) {
                 p["furniture"][0]["size"] = {1e9, 1e9, 1e9};
               }),
       "furniture[0].size must be positive"},
      {variant("far_center",
               [](json& p) {
                 p["furniture"][0]["center"] = {1e9, 1e9};
               }),
       "furniture[0].center [1e+09, 1e+09] is off the footprint"},
      {variant("far_footprint", [](json& p) { p["footprint"][1][0] = 1e300; }),
       "footprint[1] = [1e+300, -5] is out of range"},
      {variant(
           "figure_eight",
           [](json& p) { std::swap(p["rooms"][0]["polygon"][0], p["rooms"][0]["polygon"][1]); }),
       "rooms[0].polygon intersects itself"},
      {variant("walked_twice",
               [](json& p) {
                 json& polygon = p["rooms"][0]["polygon"];
                 const json once = polygon;
                 for (const json& point : once) polygon.push_back(point);
               }),
       "rooms[0].polygon repeats the vertex"},
      {variant("bright",
               [](json& p) {
                 p["furniture"][0]["material"]["color"] = {2, 0, 0};
               }),
       "furniture[0].material.color must be linear RGB in [0, 1]"},
  };
  const fs::path overflow = dir / "overflow" / "overflow.house.json";
  make_directories(overflow.parent_path());
  std::string text = golden;
  text.replace(text.find("\"wall_height\": "), 15, "\"wall_height\": 1e999, \"x\": ");
  write_file_atomic(overflow, text);
  cases.push_back({overflow, "not valid JSON: number overflow"});

  for (const auto& [plan, words] : cases) {
    SCOPED_TRACE(plan.string());
    const std::string expected = plan.string() + ": " + words;
    for (const std::string& command :
         {"snapshot --house " + plan.string() + " --out " + (dir / "out").string(),
          "figure crops --house " + plan.string() + " --out " + (dir / "out").string(),
          "houses --stats " + plan.parent_path().string()}) {
      const Outcome o = run(command);
      EXPECT_EQ(o.status, 1) << command << ": " << o.output;
      EXPECT_EQ(o.output.rfind("unscene: error: ", 0), 0u) << o.output;
      EXPECT_NE(o.output.find(expected), std::string::npos) << o.output;
      EXPECT_EQ(std::count(o.output.begin(), o.output.end(), '\n'), 1) << o.output;
    }
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "rgb.png"));
}

}  // namespace
}  // namespace unscene

// Issue 15, section 2: options are checked before any work starts (exit 2, nothing written).
namespace unscene {
namespace {

TEST(Cli, OptionsOutOfRangeAreUsageErrorsBeforeAnyWork) {
  const fs::path dir = scratch("options");
  ASSERT_EQ(run("houses --split val --count 1 --seed 5 --out " + (dir / "houses").string()).status,
            0);
  ASSERT_EQ(run("episodes --houses " + (dir / "houses").string() +
                " --split val --count 2 --seed 2 --out " + (dir / "val.json.gz").string())
                .status,
            0);
  const std::string out = (dir / "out").string();
  const std::string base = "run --houses " + (dir / "houses").string() + " --episodes " +
                           (dir / "val.json.gz").string() + " --agent random --out " + out + " ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {base + "--threads 100000", "--threads must lie in [1, 256], not 100000"},
      {base + "--threads 0", "--threads must lie in [1, 256], not 0"},
      {base + "--video --fps 0", "--fps must lie in [1, 120], not 0"},
      {base + "--video --preset bogus", "--preset must be one of ultrafast,"},
      {base + "--video --crf -1", "--crf must lie in [0, 51], not -1"},
      {base + "--video --crf 100", "--crf must lie in [0, 51], not 100"},
      {base + "--max-episodes -1", "--max-episodes: must be an integer of at least 1, not '-1'"},
      {base + "--max-episodes 0", "--max-episodes: must be an integer of at least 1, not '0'"},
      {base + "--seed -1", "--seed: a seed is a decimal integer in [0, 2^64 - 1], not '-1'"},
      {base + "--seed 18446744073709551616", "not '18446744073709551616'"},
      {"eval --houses " + (dir / "houses").string() + " --episodes " +
           (dir / "val.json.gz").string() + " --presets random --threads 100000 --out " + out,
       "--threads must lie in [1, 256]"},
      {"render " + out + " --episode 0 --fps 0 --out " + out, "--fps must lie in [1, 120], not 0"},
      {"render " + out + " --episode 0 --preset bogus --out " + out, "not 'bogus'"},
      {"render " + out + " --episode 0 --crf 100 --out " + out, "--crf must lie in [0, 51]"},
      {"snapshot --house " + std::string(UNSCENE_TEST_DATA) + "/golden_house.house.json --out " +
           out + " --yaw inf",
       "--yaw must be a number of degrees in [-360, 360], not inf"},
      {"snapshot --house " + std::string(UNSCENE_TEST_DATA) + "/golden_house.house.json --out " +
           out + " --position 1e300,0,0",
       "--position coordinates must be finite and within 10000 m"},
  };
  for (const auto& [command, words] : cases) {
    const Outcome o = run(command);
    EXPECT_EQ(o.status, 2) << command << "\n" << o.output;
    EXPECT_EQ(o.output.rfind("unscene: usage: ", 0), 0u) << o.output;
    EXPECT_NE(o.output.find(words), std::string::npos) << command << "\n" << o.output;
    EXPECT_FALSE(fs::exists(out)) << command;  // nothing written, no run.json left "running"
  }
  // The largest seed is a seed.
  EXPECT_EQ(run(base + "--seed 18446744073709551615").status, 0);
}

}  // namespace
}  // namespace unscene

// Issue 15, section 2: records are validated before anything is drawn from them.
namespace unscene {
namespace {

TEST(Cli, BadRecordsAreRefusedInOneLineNamingTheFileAndLine) {
  const fs::path dir = scratch("bad_records");
  const std::string houses = (dir / "houses").string(), episodes = (dir / "val.json.gz").string();
  ASSERT_EQ(run("houses --split val --count 1 --seed 5 --out " + houses).status, 0);
  ASSERT_EQ(run("episodes --houses " + houses + " --split val --count 1 --seed 2 --out " + episodes)
                .status,
            0);
  const fs::path good = dir / "good";
  ASSERT_EQ(run("run --houses " + houses + " --episodes " + episodes +
                " --agent shortest-path --out " + good.string())
                .status,
            0);
  const fs::path steps = good / "episodes" / "0" / "steps.jsonl";
  const std::string original = read_file(steps);
  const std::string line2 =
      original.substr(original.find('\n') + 1,
                      original.find('\n', original.find('\n') + 1) - original.find('\n') - 1);
  // Line 2 of steps.jsonl (t = 1) edited one way or another.
  auto with_line2 = [&](const std::string& from, const std::string& to) {
    std::string line = line2;
    const size_t at = line.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    line.replace(at, from.size(), to);
    std::string text = original;
    text.replace(text.find(line2), line2.size(), line);
    return text;
  };
  const std::string position =
      line2.substr(line2.find("\"position\":"),
                   line2.find(']', line2.find("\"position\":")) + 1 - line2.find("\"position\":"));
  const std::string action =
      line2.substr(line2.find("\"action\":"),
                   line2.find(',', line2.find("\"action\":")) - line2.find("\"action\":"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {with_line2(position, "\"position\":[1e9,0.01,1e9]"),
       "steps.jsonl:2: field 'position' = [1000000000.0,0.01,1000000000.0] is out of range"},
      {with_line2(action, "\"action\":\"FLY\""), "steps.jsonl:2: unknown action 'FLY'"},
      {with_line2(action, "\"action\":\"turn_left\""), "steps.jsonl:2: unknown action 'turn_left'"},
      {with_line2("\"t\":1", "\"t\":-1"), "steps.jsonl:2: field 't' = -1 is out of range"},
      {with_line2("\"t\":1", "\"t\":7"), "steps.jsonl:2: field 't' = 7, expected 1"},
      {with_line2("\"yaw\":", "\"yawn\":"), "steps.jsonl:2: missing field 'yaw'"},
      {original.substr(0, original.size() / 2), "steps.jsonl:"},
  };
  for (const auto& [text, words] : cases) {
    write_file_atomic(steps, text);
    const auto started = std::chrono::steady_clock::now();
    const Outcome o = run("render " + good.string() + " --episode 0 --out " + (dir / "r").string());
    EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(20));
    EXPECT_TRUE(one_line_error(o, words)) << words << "\n" << o.output;
    EXPECT_NE(o.output.find(steps.string()), std::string::npos) << o.output;
    EXPECT_FALSE(fs::exists(dir / "r" / "video.mp4"));
  }
  write_file_atomic(steps, original);
  // episode.json: the record's format and version, and its metrics' fields.
  const fs::path episode = good / "episodes" / "0" / "episode.json";
  const std::string info = read_file(episode);
  std::string old = info;
  old.replace(old.find("\"format\":\"unscene.episode\","), 27, "");
  write_file_atomic(episode, old);
  EXPECT_TRUE(
      one_line_error(run("render " + good.string() + " --episode 0 --out " + (dir / "r").string()),
                     "episode.json: missing field 'format'"));
  std::string future = info;
  future.replace(future.find("\"version\":1"), 11, "\"version\":9");
  write_file_atomic(episode, future);
  EXPECT_TRUE(
      one_line_error(run("render " + good.string() + " --episode 0 --out " + (dir / "r").string()),
                     "unsupported record version 9 (expected 1)"));
  std::string metrics = info;
  metrics.replace(metrics.find("\"spl\":"), 6, "\"spx\":");
  write_file_atomic(episode, metrics);
  EXPECT_TRUE(
      one_line_error(run("render " + good.string() + " --episode 0 --out " + (dir / "r").string()),
                     "episode.json: metrics: missing field 'spl'"));
  write_file_atomic(episode, info);
  EXPECT_EQ(run("render " + good.string() + " --episode 0 --out " + (dir / "r").string()).status,
            0);
}

// A policy draws its actions unless --policy-greedy says otherwise (habitat-baselines
// evaluates so); the caption says which, and the two are separate runs.
TEST(Cli, EvalSaysHowThePoliciesActAndKeepsTheirRunsApart) {
  const fs::path dir = scratch("eval-policy");
  const fs::path houses = dir / "houses";
  ASSERT_EQ(run("houses --split val --count 1 --seed 5 --out " + houses.string()).status, 0);
  const fs::path episodes = dir / "val.json.gz";
  ASSERT_EQ(run("episodes --houses " + houses.string() + " --split val --count 1 --seed 2 --out " +
                episodes.string())
                .status,
            0);
  const std::string eval = "eval --houses " + houses.string() + " --episodes " + episodes.string() +
                           " --presets gtpoint+pointnav --nav policy --out " +
                           (dir / "out").string();
  const Outcome sampled = run(eval);
  ASSERT_EQ(sampled.status, 0) << sampled.output;
  const std::string md = read_file(dir / "out" / "table1.md");
  EXPECT_NE(md.find("; policies sample their actions)."), std::string::npos) << md;
  const Outcome greedy = run(eval + " --policy-greedy");
  ASSERT_EQ(greedy.status, 0) << greedy.output;
  const std::string greedy_md = read_file(dir / "out" / "table1.md");
  EXPECT_NE(greedy_md.find("likeliest action (`--policy-greedy`)"), std::string::npos) << greedy_md;
  int runs = 0;
  for (const auto& entry : fs::directory_iterator(dir / "out" / "runs"))
    runs += fs::exists(entry.path() / "summary.md");
  EXPECT_EQ(runs, 2) << "the greedy run reused the sampled one";
  // The planner acts by no policy: the caption says nothing of one.
  ASSERT_EQ(run("eval --houses " + houses.string() + " --episodes " + episodes.string() +
                " --presets gtpoint+pointnav --out " + (dir / "planner").string())
                .status,
            0);
  const std::string planner_md = read_file(dir / "planner" / "table1.md");
  EXPECT_EQ(planner_md.find("; policies"), std::string::npos) << planner_md;
}

}  // namespace
}  // namespace unscene
