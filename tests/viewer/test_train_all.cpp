// `unscene train all`: the stage list, and a rerun that skips finished stages, runs the
// rest and stops at the first failure with a one-line error naming the stage.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <string>

#include "sim/io.h"
#include "tests/viewer/helpers.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

using Outcome = testing::CommandOutcome;

Outcome unscene(const std::string& args) { return testing::run_unscene(args); }

const std::array<const char*, 26> kStages = {"houses-train",
                                             "houses-val",
                                             "collect-train",
                                             "collect-val",
                                             "mapper-lstm",
                                             "mapper-cnn",
                                             "mapper-lstm-nomaps",
                                             "point-nomaps",
                                             "collect-train-point",
                                             "collect-val-point",
                                             "point-predmaps",
                                             "seg-rgbd",
                                             "mapper-anticipation-synthetic",
                                             "mapper-anticipation",
                                             "collect-train-anticipation",
                                             "collect-val-anticipation",
                                             "collect-train-gtmaps",
                                             "point-gtmaps",
                                             "houses-train-large",
                                             "collect-train-gtmaps-goal",
                                             "point-gtmaps-goal",
                                             "point-anticipation",
                                             "policy-pointnav",
                                             "policy-vanilla",
                                             "policy-gtmaps",
                                             "policy-mapgen"};

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(UNSCENE_TEST_TMP) / "train-all" / name;
  fs::remove_all(dir);
  fs::create_directories(dir / "stages");
  return dir;
}

TEST(TrainAll, ListsEveryShippedModelInDependencyOrder) {
  const Outcome o = unscene("train all --out /tmp/x --dry-run");
  ASSERT_EQ(o.status, 0) << o.output;
  size_t lines = 0, at = 0;
  for (size_t next; (next = o.output.find('\n', at)) != std::string::npos; at = next + 1) ++lines;
  EXPECT_EQ(lines, kStages.size());
  // The anticipation mapper bundles the segmenter, so it comes after it; the predicted-maps
  // point model reads the paper's mapper.
  EXPECT_LT(o.output.find("train segmentation"), o.output.find("train completion"));
  EXPECT_LT(o.output.find("train completion"), o.output.find("train finetune"));
  EXPECT_LT(o.output.find("--out /tmp/x/models/mapper-lstm.pt"),
            o.output.find("--mapper /tmp/x/models/mapper-lstm.pt"));
  // The anticipation point predictor learns from the maps of the fine-tuned mapper.
  EXPECT_LT(o.output.find("--out /tmp/x/models/mapper-anticipation.pt"),
            o.output.find("--mapper /tmp/x/models/mapper-anticipation.pt"));
  EXPECT_NE(o.output.find("--maps recorded"), std::string::npos);
  // The predicted-maps policy reads the fine-tuned anticipation mapper's maps.
  EXPECT_LT(o.output.find("--out /tmp/x/models/mapper-anticipation.pt"),
            o.output.find("--inputs depth,maps"));
  // ... and starts from the GT-maps policy, trained before it.
  const size_t init = o.output.find("--init /tmp/x/models/policy-gtmaps.pt");
  ASSERT_NE(init, std::string::npos);
  EXPECT_LT(o.output.find("--out /tmp/x/models/policy-gtmaps.pt"), init);
  EXPECT_NE(o.output.find("--seed 8 --out /tmp/x/houses-val"), std::string::npos)
      << "validation houses must not be the evaluation houses (seed 7)";
}

TEST(TrainAll, ARerunSkipsFinishedStagesRunsTheRestAndNamesTheStageThatFails) {
  const fs::path dir = scratch("rerun");
  // Every stage but the two house sets and the validation collection is marked finished.
  for (const char* stage : kStages)
    if (std::string(stage) != "houses-val" && std::string(stage) != "collect-val" &&
        std::string(stage) != "houses-train")
      write_file_atomic(dir / "stages" / (std::string(stage) + ".done"), "test\n");
  write_file_atomic(dir / "stages" / "houses-train.done", "test\n");
  // houses-val runs for real; collect-val then runs on it.
  fs::create_directories(dir / "houses-val");
  write_file_atomic(dir / "houses-val" / "broken.house.json", "{ not json");
  const Outcome o = unscene("train all --out " + dir.string());
  EXPECT_EQ(o.status, 1) << o.output;
  EXPECT_NE(o.output.find("houses-train: done already"), std::string::npos) << o.output;
  EXPECT_TRUE(fs::exists(dir / "stages" / "houses-val.done"));
  EXPECT_TRUE(fs::exists(dir / "houses-val" / "val-8-0019.house.json"));
  EXPECT_NE(o.output.find("stage collect-val failed"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir / "stages" / "collect-val.done"));
  EXPECT_EQ(o.output.find("mapper-lstm: "), std::string::npos)
      << "nothing runs after a failed stage";
}

}  // namespace
}  // namespace unscene
