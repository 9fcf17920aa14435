#include "viewer/cli/train_all_command.h"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// One stage of `train all`: an `unscene` command line and the file it leaves when done.
struct Stage {
  std::string name;
  std::vector<std::string> args;
};

// Every shipped model, from nothing, in dependency order. Held-out validation houses use
// seed 8, so the 20 evaluation houses of docs/results.md (seed 7) stay unseen.
std::vector<Stage> stages(const std::string& dir) {
  const std::string houses_train = dir + "/houses-train", houses_val = dir + "/houses-val";
  const std::string data = dir + "/data-train", val = dir + "/data-val", models = dir + "/models";
  // Collected again with the anticipation mapper riding along: its point predictor learns
  // from its maps, and the other three from the larger set's crops and views.
  const std::string data_ant = dir + "/data-train-anticipation",
                    val_ant = dir + "/data-val-anticipation";
  const std::string data_point = dir + "/data-train-point", val_point = dir + "/data-val-point";
  // The GT-maps point predictor reads no image and no mapper: a larger set, at a small view.
  const std::string data_gt = dir + "/data-train-gtmaps";
  // The paper's GT-maps point predictor (label P_GT): five times the houses.
  const std::string houses_large = dir + "/houses-train-large",
                    data_goal = dir + "/data-train-gtmaps-goal";
  auto mapper = [&](const std::string& variant, const std::string& file, const std::string& epochs,
                    std::vector<std::string> extra = {}) {
    Stage s{file,
            {"train", "mapper", "--data", data, "--val", val, "--out", models + "/" + file + ".pt",
             "--variant", variant, "--epochs", epochs, "--threads", "1", "--resume"}};
    s.args.insert(s.args.end(), extra.begin(), extra.end());
    return s;
  };
  auto collect = [&](const std::string& name, const std::string& houses, const std::string& split,
                     const std::string& episodes, const std::string& seed, const std::string& out,
                     std::vector<std::string> extra = {}) {
    Stage s{name,
            {"train", "collect", "--houses", houses, "--split", split, "--episodes", episodes,
             "--seed", seed, "--out", out, "--threads", "2"}};
    s.args.insert(s.args.end(), extra.begin(), extra.end());
    return s;
  };
  const std::vector<std::string> aligned = {"--aligned", "--window", "8", "--batch", "8"};
  auto point = [&](const std::string& maps, const std::string& file, std::vector<std::string> extra,
                   const std::string& train_data, const std::string& val_data) {
    Stage s{file,
            {"train", "point", "--data", train_data, "--val", val_data, "--out",
             models + "/" + file + ".pt", "--maps", maps, "--threads", "1", "--resume"}};
    s.args.insert(s.args.end(), extra.begin(), extra.end());
    return s;
  };
  // The policies (docs/cli.md, `train policy`): two DD-PPO workers, imitation first, each
  // stopped by its minutes (no policy reaches the frames); the card measures each on the
  // held-out houses.
  auto policy = [&](const std::string& file, const std::string& task, const std::string& inputs,
                    const std::string& episodes, const std::string& minutes,
                    const std::string& imitation, const std::string& val_episodes,
                    std::vector<std::string> extra = {}) {
    Stage s{file,
            {"train",
             "policy",
             "--houses",
             houses_train,
             "--episodes",
             episodes,
             "--task",
             task,
             "--inputs",
             inputs,
             "--out",
             models + "/" + file + ".pt",
             "--frames",
             "3000000",
             "--max-minutes",
             minutes,
             "--imitation-frames",
             imitation,
             "--workers",
             "2",
             "--val",
             houses_val,
             "--val-episodes",
             val_episodes,
             "--seed",
             "1",
             "--resume"}};
    s.args.insert(s.args.end(), extra.begin(), extra.end());
    return s;
  };
  // The room-navigation policies' sizes: narrow, so that every shipped model together stays
  // under 20 MB.
  const std::vector<std::string> narrow = {"--width", "8", "--feature", "64", "--hidden", "64"};
  const auto with = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  return {
      {"houses-train",
       {"houses", "--split", "train", "--count", "200", "--seed", "3", "--out", houses_train}},
      {"houses-val",
       {"houses", "--split", "val", "--count", "20", "--seed", "8", "--out", houses_val}},
      collect("collect-train", houses_train, "train", "300", "21", data),
      collect("collect-val", houses_val, "val", "40", "22", val),
      mapper("lstm", "mapper-lstm", "6", aligned),
      mapper("cnn", "mapper-cnn", "2", aligned),
      mapper("lstm-nomaps", "mapper-lstm-nomaps", "2", aligned),
      {"seg-rgbd",
       {"train", "segmentation", "--houses", houses_train, "--val-houses", houses_val, "--episodes",
        "400", "--val-episodes", "30", "--width", "16", "--epochs", "6", "--out",
        models + "/seg-rgbd.pt", "--resume"}},
      {"mapper-anticipation-synthetic",
       {"train", "completion", "--train-houses", "1200", "--val-houses", "40", "--segmenter",
        models + "/seg-rgbd.pt", "--point-noise", "0.5", "--epochs", "3", "--out",
        models + "/mapper-anticipation-synthetic.pt", "--resume"}},
      {"mapper-anticipation",
       {"train", "finetune", "--init", models + "/mapper-anticipation-synthetic.pt", "--houses",
        houses_train, "--val-houses", houses_val, "--episodes", "150", "--val-episodes", "30",
        "--epochs", "3", "--out", models + "/mapper-anticipation.pt", "--resume"}},
      collect("collect-train-anticipation", houses_train, "train", "600", "21", data_ant,
              {"--mapper", models + "/mapper-anticipation.pt"}),
      collect("collect-val-anticipation", houses_val, "val", "100", "22", val_ant,
              {"--mapper", models + "/mapper-anticipation.pt"}),
      // The point predictors learn from the larger set (the shipped cards' commands), but the
      // paper's: it learns from its mapper's maps on episodes that mapper was not trained on.
      collect("collect-train-gtmaps", houses_train, "train", "2000", "41", data_gt,
              {"--renderer", "embree", "--resolution", "64"}),
      point("gt", "point-gtmaps", {"--image-features", "0", "--epochs", "3", "--max-minutes", "40"},
            data_gt, val_ant),
      {"houses-train-large",
       {"houses", "--split", "train", "--count", "1000", "--seed", "13", "--out", houses_large}},
      collect("collect-train-gtmaps-goal", houses_large, "train", "2000", "41", data_goal,
              {"--renderer", "embree", "--resolution", "64"}),
      point("gt", "point-gtmaps-goal",
            {"--image-features", "0", "--label", "goal", "--relative-loss", "--epochs", "5",
             "--max-minutes", "30"},
            data_goal, val_ant),
      point("recorded", "point-anticipation", {"--relative-loss", "--epochs", "1"}, data_ant,
            val_ant),
      point("none", "point-nomaps", {"--epochs", "3", "--max-minutes", "10"}, data_ant, val_ant),
      collect("collect-train-point", houses_train, "train", "400", "31", data_point),
      collect("collect-val-point", houses_val, "val", "100", "32", val_point),
      point("predicted", "point-predmaps",
            {"--mapper", models + "/mapper-lstm.pt", "--epochs", "2", "--max-minutes", "10"},
            data_point, val_point),
      // Cloning, then two DAgger rounds in which the expert takes over stalled episodes; then
      // PPO, its rate falling to zero over the hour.
      policy("policy-pointnav", "pointnav", "depth", "2000", "60", "300000", "50",
             {"--dagger-rounds", "2", "--linear-decay"}),
      // Cloning, three DAgger rounds with takeovers, then PPO at a falling rate, for the hour
      // that the predicted-maps policy has in all (its own 30 minutes and the GT-maps
      // policy's it starts from).
      policy("policy-vanilla", "roomnav", "rgb,depth", "1000", "60", "400000", "30",
             with(narrow, {"--linear-decay"})),
      // Trained before the DAgger takeovers and the falling rate, as shipped.
      policy("policy-gtmaps", "roomnav", "depth,gtmaps", "1000", "30", "400000", "30",
             with(narrow, {"--dagger-patience", "0"})),
      // The anticipation mapper runs at every step, which leaves the predicted-maps policy a
      // quarter of the others' frames: it starts from the GT-maps policy, whose inputs have
      // the same form, and learns the predicted maps by PPO alone (30 + 30 minutes).
      policy("policy-mapgen", "roomnav", "depth,maps", "1000", "30", "0", "30",
             with(narrow, {"--mapper", models + "/mapper-anticipation.pt", "--init",
                           models + "/policy-gtmaps.pt", "--linear-decay"})),
  };
}

std::string shell_line(const std::vector<std::string>& args) {
  std::string line = "unscene";
  for (const std::string& a : args) line += " " + a;
  return line;
}

// Runs this executable with `args`; returns its exit status.
int run_self(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::string self = "unscene";
  argv.push_back(self.data());
  std::vector<std::string> copy = args;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) throw Error("train all: cannot start a stage (fork failed)");
  if (pid == 0) {
    execv("/proc/self/exe", argv.data());
    std::perror("unscene: error: train all: cannot run a stage");
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error("train all: lost a stage (waitpid failed)");
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct AllOptions {
  std::string out;
  bool dry_run = false;
};

void train_all(const AllOptions& o) {
  const std::vector<Stage> list = stages(o.out);
  const fs::path done_dir = fs::path(o.out) / "stages";
  if (o.dry_run) {
    for (const Stage& s : list) std::printf("%s\n", shell_line(s.args).c_str());
    return;
  }
  fs::create_directories(done_dir);
  fs::create_directories(fs::path(o.out) / "models");
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < list.size(); ++i) {
    const Stage& s = list[i];
    const fs::path marker = done_dir / (s.name + ".done");
    if (fs::exists(marker)) {
      std::printf("[%zu/%zu] %s: done already (%s)\n", i + 1, list.size(), s.name.c_str(),
                  marker.c_str());
      continue;
    }
    std::printf("[%zu/%zu] %s: %s\n", i + 1, list.size(), s.name.c_str(),
                shell_line(s.args).c_str());
    const auto stage_start = std::chrono::steady_clock::now();
    const int status = run_self(s.args);
    if (status != 0)
      throw Error("train all: stage " + s.name + " failed (exit " + std::to_string(status) +
                  "); fix it and rerun: finished stages are kept and unfinished models resume");
    const double minutes =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start).count() / 60;
    write_file_atomic(marker, shell_line(s.args) + "\nminutes " + std::to_string(minutes) + "\n");
    std::printf("[%zu/%zu] %s: finished in %.1f minutes\n", i + 1, list.size(), s.name.c_str(),
                minutes);
  }
  const double minutes =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 60;
  std::printf(
      "train all: every model is in %s/models (%.1f minutes this run); copy them to "
      "assets/models\n",
      o.out.c_str(), minutes);
}

}  // namespace

void add_train_all_command(CLI::App* train) {
  auto o = std::make_shared<AllOptions>();
  CLI::App* all = train->add_subcommand("all",
                                        "Train every shipped model from nothing: houses, data, the "
                                        "paper's models, the anticipation mapper");
  all->add_option("--out", o->out, "working directory: houses, data, models/ and stage markers")
      ->required();
  all->add_flag("--dry-run", o->dry_run, "print the stages' commands and stop");
  all->callback([o] { train_all(*o); });
}

}  // namespace unscene
