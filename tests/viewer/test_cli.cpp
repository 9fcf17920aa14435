// Runs the real `unscene` binary: exit codes, one-line errors, byte-identical reruns.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include "sim/io.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int status;
  std::string output;  // stdout and stderr together
};

Outcome run(const std::string& args) {
  const std::string command = std::string(UNSCENE_BINARY) + " " + args + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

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
  ASSERT_EQ(run("houses --split val --count 12 --seed 4 --out " + (dir / "houses").string()).status, 0);
  const std::string cmd = "figure priors --houses " + (dir / "houses").string() + " --out ";
  ASSERT_EQ(run(cmd + (dir / "a").string()).status, 0);
  ASSERT_EQ(run(cmd + (dir / "b").string()).status, 0);
  for (const char* ext : {".pdf", ".svg", ".png"}) {
    const std::string a = read_file(dir / "a" / (std::string("priors") + ext));
    EXPECT_GT(a.size(), 1000u) << ext;
    EXPECT_EQ(a, read_file(dir / "b" / (std::string("priors") + ext))) << ext;
  }
  EXPECT_EQ(read_file(dir / "a" / "priors.pdf").rfind("%PDF", 0), 0u);
  const Outcome missing = run("figure priors --houses " + (dir / "none").string() + " --out " +
                              (dir / "c").string());
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none: not a directory"), std::string::npos) << missing.output;
  EXPECT_EQ(std::count(missing.output.begin(), missing.output.end(), '\n'), 1);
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
  const std::string eval = "eval --houses " + houses.string() + " --episodes " +
                           episodes.string() + " --presets random,shortest-path --nav oracle --out " +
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
  // Every CSV row of the long table has its nine fields: 2 presets x (all + 5 types).
  const std::string long_csv = read_file(dir / "out" / "table1_long.csv");
  int rows = 0;
  for (size_t at = 0, next; (next = long_csv.find('\n', at)) != std::string::npos; at = next + 1, ++rows)
    EXPECT_EQ(std::count(long_csv.begin() + at, long_csv.begin() + next, ','), 8);
  EXPECT_EQ(rows, 1 + 2 * 6);
  EXPECT_TRUE(fs::exists(dir / "out" / "runs" / "shortest-path" / "summary.md"));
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
                         " --agent shortest-path --out " + (houses / "run").string());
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

}  // namespace
}  // namespace unscene
