// `unscene figure training-curves`: policy training logs read into curves, drawn into three
// files byte-identically on a rerun, and bad logs refused in one line naming file and line.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "sim/error.h"
#include "sim/io.h"
#include "tests/viewer/helpers.h"
#include "viewer/figures/training_curves.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(UNSCENE_TEST_TMP) / "training_curves" / name;
  fs::remove_all(dir);
  make_directories(dir);
  return dir;
}

// A log as `unscene train policy` writes it: `imitation` updates first, then PPO.
std::string policy_log(int updates, int imitation, double seconds_per_update) {
  std::string text;
  for (int u = 1; u <= updates; ++u) {
    const double spl = 0.9 * u / updates;
    text += "{\"update\":" + std::to_string(u) + ",\"frames\":" + std::to_string(2048 * u) +
            ",\"seconds\":" + std::to_string(seconds_per_update * u) +
            ",\"spl\":" + std::to_string(spl) + ",\"success\":" + std::to_string(spl + 0.05) +
            ",\"reward\":" + std::to_string(0.1 * u - 0.3) + ",\"phase\":\"" +
            (u <= imitation ? "imitation" : "ppo") + "\"}\n";
  }
  return text;
}

std::string expect_error(const TrainingCurvesFigure& figure) {
  try {
    draw_training_curves_figure(figure);
  } catch (const UsageError& e) {
    ADD_FAILURE() << "a usage error, not a bad log: " << e.what();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(TrainingCurves, ReadsALogAndFindsTheImitationToPpoSwitch) {
  const fs::path dir = scratch("read");
  const fs::path log = dir / "warm.pt.log.jsonl";
  write_file_atomic(log, policy_log(6, 2, 3.0) + "\n");  // a blank line is no update
  const TrainingCurve curve = read_training_curve(log.string(), "warm", "spl");
  ASSERT_EQ(curve.points.size(), 6u);
  EXPECT_EQ(curve.points[5].frames, 6 * 2048);
  EXPECT_DOUBLE_EQ(curve.points[5].seconds, 18.0);
  EXPECT_NEAR(curve.points[5].value, 0.9, 1e-6);
  EXPECT_TRUE(curve.has_phase);
  EXPECT_EQ(curve.switch_index, 1);  // the last imitation update

  write_file_atomic(log, policy_log(4, 0, 3.0));
  const TrainingCurve pure = read_training_curve(log.string(), "ppo", "reward");
  EXPECT_EQ(pure.switch_index, -1);
  EXPECT_NEAR(pure.points[0].value, -0.2, 1e-6);
}

TEST(TrainingCurves, WritesThreeFilesByteIdenticallyOnARerun) {
  const fs::path dir = scratch("draw");
  write_file_atomic(dir / "warm.log.jsonl", policy_log(12, 4, 2.5));
  write_file_atomic(dir / "ppo.log.jsonl", policy_log(10, 0, 2.0));
  TrainingCurvesFigure figure;
  figure.logs = {"BC + DAgger, then PPO=" + (dir / "warm.log.jsonl").string(),
                 "PPO=" + (dir / "ppo.log.jsonl").string()};
  figure.metric = "reward";
  figure.out = (dir / "in-process" / "reward").string();
  EXPECT_EQ(draw_training_curves_figure(figure), fs::path(figure.out));
  for (const char* ext : {".pdf", ".svg", ".png"})
    EXPECT_GT(fs::file_size(figure.out + ext), 1000u) << ext;

  // Cairo numbers its SVG surfaces per process, so reruns are compared as the command's.
  const std::string command =
      "figure training-curves --log 'BC + DAgger, then PPO=" + (dir / "warm.log.jsonl").string() +
      "' --log PPO=" + (dir / "ppo.log.jsonl").string() + " --out ";
  for (const char* rerun : {"a", "b"}) {
    const testing::CommandOutcome o =
        testing::run_unscene(command + (dir / rerun / "spl").string());
    ASSERT_EQ(o.status, 0) << o.output;
  }
  for (const char* ext : {".pdf", ".svg", ".png"}) {
    const std::string a = read_file(dir / "a" / (std::string("spl") + ext));
    EXPECT_GT(a.size(), 1000u) << ext;
    EXPECT_TRUE(a == read_file(dir / "b" / (std::string("spl") + ext))) << ext;
  }
  EXPECT_EQ(read_file(dir / "a" / "spl.pdf").rfind("%PDF", 0), 0u);
  const std::string png = read_file(dir / "a" / "spl.png");
  ASSERT_GT(png.size(), 24u);
  const int width = (static_cast<uint8_t>(png[18]) << 8) | static_cast<uint8_t>(png[19]);
  EXPECT_EQ(width, 2100);  // 7 in at 300 dpi
}

TEST(TrainingCurves, ABadLineIsAnErrorNamingFileAndLineAndNothingIsWritten) {
  const fs::path dir = scratch("bad");
  const fs::path good = dir / "good.log.jsonl", bad = dir / "bad.log.jsonl";
  write_file_atomic(good, policy_log(3, 1, 1.0));
  const std::string lines = policy_log(2, 1, 1.0);
  TrainingCurvesFigure figure;
  figure.out = (dir / "out" / "curves").string();
  figure.logs = {"good=" + good.string(), "bad=" + bad.string()};
  auto refused = [&](const std::string& log, const std::string& words) {
    write_file_atomic(bad, log);
    const std::string message = expect_error(figure);
    EXPECT_NE(message.find(words), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  };
  refused(lines + "{\"frames\": 3\n", bad.string() + ":3: not valid JSON");
  refused(lines + "[1, 2]\n", bad.string() + ":3: expected a JSON object");
  refused("{\"frames\":1,\"spl\":0.5}\n", bad.string() + ":1: missing field 'seconds'");
  refused(lines + "{\"seconds\":1,\"spl\":0.5}\n", bad.string() + ":3: missing field 'frames'");
  refused(lines + "\n{\"frames\":1,\"seconds\":2}\n", bad.string() + ":4: missing field 'spl'");
  refused("{\"frames\":1,\"seconds\":2,\"spl\":1.5}\n", bad.string() + ":1: field 'spl' = 1.5");
  refused("{\"frames\":1,\"seconds\":\"2\",\"spl\":0.5}\n",
          bad.string() + ":1: field 'seconds' must be a finite number");
  refused("", bad.string() + ": no updates logged");
  figure.metric = "reward";
  refused("{\"frames\":1,\"seconds\":2,\"spl\":0.5}\n",
          bad.string() + ":1: missing field 'reward'");

  fs::remove(bad);
  const std::string missing = expect_error(figure);
  EXPECT_EQ(missing.rfind(bad.string() + ": cannot read", 0), 0u) << missing;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(TrainingCurves, MalformedArgumentsAreUsageErrors) {
  TrainingCurvesFigure figure;
  figure.out = (scratch("usage") / "curves").string();
  figure.logs = {"no-label-here.jsonl"};
  EXPECT_THROW(draw_training_curves_figure(figure), UsageError);
  figure.logs = {"=only-a-path.jsonl"};
  EXPECT_THROW(draw_training_curves_figure(figure), UsageError);
  figure.logs = {"label="};
  EXPECT_THROW(draw_training_curves_figure(figure), UsageError);
  figure.logs = {"a=x.jsonl"};
  figure.metric = "loss";
  EXPECT_THROW(draw_training_curves_figure(figure), UsageError);
}

TEST(TrainingCurves, TheCommandExitsTwoOnUsageAndOneWithOneLineOnABadLog) {
  const fs::path dir = scratch("cli");
  const fs::path log = dir / "policy.pt.log.jsonl";
  write_file_atomic(log, policy_log(5, 2, 4.0) + "not json\n");
  const std::string out = " --out " + (dir / "curves").string();
  EXPECT_EQ(testing::run_unscene("figure training-curves --log " + log.string() + out).status, 2);
  EXPECT_EQ(testing::run_unscene("figure training-curves --log a=" + log.string() + out +
                                 " --metric loss")
                .status,
            2);
  const testing::CommandOutcome bad =
      testing::run_unscene("figure training-curves --log 'warm start=" + log.string() + "'" + out);
  EXPECT_EQ(bad.status, 1);
  EXPECT_EQ(bad.output.rfind("unscene: error: " + log.string() + ":6: not valid JSON", 0), 0u)
      << bad.output;
  EXPECT_EQ(std::count(bad.output.begin(), bad.output.end(), '\n'), 1) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "curves.png"));

  write_file_atomic(log, policy_log(5, 2, 4.0));
  const testing::CommandOutcome ok =
      testing::run_unscene("figure training-curves --log 'warm start=" + log.string() +
                           "' --log 'again=" + log.string() + "' --metric success" + out);
  EXPECT_EQ(ok.status, 0) << ok.output;
  for (const char* ext : {".pdf", ".svg", ".png"})
    EXPECT_TRUE(fs::exists(dir / (std::string("curves") + ext))) << ext;
}

}  // namespace
}  // namespace unscene
