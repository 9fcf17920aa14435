#include "viewer/cli/eval_command.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "agent/presets.h"
#include "sim/error.h"
#include "sim/io.h"
#include "sim/metrics.h"
#include "viewer/cli/cli_options.h"
#include "viewer/figures/tables.h"
#include "viewer/run/mpi_world.h"
#include "viewer/run/run_driver.h"
#include "viewer/run/run_files.h"

namespace unscene {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

struct EvalOptions {
  std::string houses;
  std::string episodes;
  std::string presets;
  std::string out;
  std::string nav = "planner";
  std::string policy;         // a policy model file in place of the presets' (a fine-tuned one)
  bool policy_sample = true;  // --policy-greedy: false
  std::string renderer = "auto";
  int threads = 1;
  int max_episodes = -1;
  uint64_t seed = 0;
  double agent_timeout_s = 30;  // exec:COMMAND presets
};

std::string mapper_label(const std::string& preset) {
  if (preset == "mapgen-cnn+pointpred+pointnav") return "CNN";
  if (preset == "mapgen-nomaps+pointpred+pointnav") return "LSTM (no maps)";
  if (preset == "mapgen+pointpred+pointnav") return "LSTM (ours)";
  if (preset == "mapgen+pointpred+pointnav+search") return "LSTM (ours), searching";
  if (preset == "gtmaps+pointpred+pointnav") return "GT maps";
  if (preset == "gtmaps+pointpred+pointnav+search") return "GT maps, searching";
  if (preset == "anticipation+pointpred+pointnav") return "Anticipation (beyond the paper)";
  return preset;
}

struct EpisodeLine {
  RoomType target;
  EpisodeMetrics metrics;
};

std::vector<EpisodeLine> read_metrics(const fs::path& run) {
  const fs::path path = run / "metrics.jsonl";
  std::vector<EpisodeLine> lines;
  for (const MetricsLine& m : parse_metrics_lines(read_file(path), path.string()))
    lines.push_back({m.target, m.metrics});
  return lines;
}

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

void evaluate(const EvalOptions& o, const std::string& command_line) {
  const std::vector<std::string> presets = split_list(o.presets);
  if (presets.empty()) throw UsageError("--presets needs at least one preset");
  // Every preset is checked (names, navigator, model files, options, inputs) and bound to
  // its configuration before any episode runs. A run directory is named by its preset and
  // binding, so an eval with other settings (--nav, --seed, other models or episodes)
  // never reuses these episodes, and a rerun with the same ones reuses every finished one.
  std::vector<RunConfig> configs;
  json runs = json::object();
  for (const std::string& preset : presets) {
    RunConfig c;
    c.houses = o.houses;
    c.episodes = o.episodes;
    c.agent = {preset, o.nav};
    c.agent.policy = o.policy;
    c.agent.policy_sample = o.policy_sample;
    c.agent.exec_timeout_s = o.agent_timeout_s;
    c.renderer = o.renderer;
    c.threads = o.threads;
    c.max_episodes = o.max_episodes;
    c.seed = o.seed;
    c.resume = true;
    c.command = command_line;
    c.out = fs::path(o.out) / "runs" / (preset + "-" + bind_run(c).key());
    runs[preset] = c.out.string();
    configs.push_back(c);
  }

  std::vector<std::pair<std::string, std::vector<EpisodeLine>>> results;
  for (const RunConfig& c : configs) {
    const std::string& preset = c.agent.preset;
    std::fflush(stdout);
    const RunSummary s = run_episodes(c);
    if (!MpiWorld::get().root()) continue;  // under mpirun the ranks share each run's episodes
    std::printf("%-36s %d episodes  success %.3f  SPL %.3f\n", preset.c_str(), s.episodes,
                s.success, s.spl);
    results.emplace_back(preset, read_metrics(c.out));
  }
  if (!MpiWorld::get().root()) return;  // rank 0 writes the tables

  // Table 1: SPL and success, overall and per target type.
  Table overall;
  // `--nav` steers the point-goal presets alone: a room-navigation policy walks by its net.
  const bool navigated = std::any_of(configs.begin(), configs.end(), [](const RunConfig& c) {
    return preset_uses_navigator(c.agent.preset);
  });
  const bool policy_acts = std::any_of(configs.begin(), configs.end(), [](const RunConfig& c) {
    return !preset_models(c.agent).policy.empty();
  });
  overall.caption =
      "RoomNav SPL and success on `" + o.episodes + "` (mean [95% bootstrap CI] over episodes" +
      (navigated ? "; `--nav " + o.nav + "`" : std::string()) +
      (o.policy.empty() ? "" : "; `--policy " + o.policy + "`") +
      (!policy_acts      ? ""
       : o.policy_sample ? "; policies sample their actions"
                         : "; policies take their likeliest action (`--policy-greedy`)") +
      ").";
  overall.header = {"Model", "Episodes", "SPL", "Success"};
  Table types;
  types.caption = "RoomNav SPL per target type (mean [95% bootstrap CI] over episodes).";
  types.header = {"Model"};
  for (int t = 0; t < kNumTargetTypes; ++t)
    types.header.push_back(std::string(name_of(static_cast<RoomType>(t))));
  Table csv;  // the long form, every number
  csv.header = {"preset", "target",  "episodes",   "spl",       "spl_lo",
                "spl_hi", "success", "success_lo", "success_hi"};
  json summary = json::object();
  for (const auto& [preset, lines] : results) {
    auto estimates = [&](int type) {
      std::vector<double> spl, success;
      for (const EpisodeLine& l : lines)
        if (type < 0 || index_of(l.target) == type) {
          spl.push_back(l.metrics.spl);
          success.push_back(l.metrics.success ? 1 : 0);
        }
      return std::make_pair(bootstrap_mean(spl, 1), bootstrap_mean(success, 2));
    };
    const auto [spl, success] = estimates(-1);
    overall.rows.push_back({paper_label(preset), std::to_string(spl.n), format_estimate(spl),
                            format_estimate(success)});
    std::vector<std::string> type_row{paper_label(preset)};
    for (int t = -1; t < kNumTargetTypes; ++t) {
      const auto [s, k] = estimates(t);
      if (t >= 0) type_row.push_back(format_estimate(s));
      csv.rows.push_back({preset, t < 0 ? "all" : std::string(name_of(static_cast<RoomType>(t))),
                          std::to_string(s.n), fixed(s.mean, 4), fixed(s.lo, 4), fixed(s.hi, 4),
                          fixed(k.mean, 4), fixed(k.lo, 4), fixed(k.hi, 4)});
    }
    types.rows.push_back(type_row);
    summary[preset] = {{"episodes", spl.n}, {"spl", spl.mean}, {"success", success.mean}};
  }
  write_table(overall, o.out, "table1");
  write_table(types, o.out, "table1_types");
  write_file_atomic(fs::path(o.out) / "table1_long.csv", csv.csv());

  // Table 2: the mappers' mIoU and per-class pixel accuracy; and the point error.
  Table maps;
  maps.caption = "Map generation (percent, over every crop cell of every type and step).";
  // Per-class pixel accuracy as the paper's Table 2, and the room class's IoU, which the
  // paper does not give but which says how well the rare class is found, not just covered.
  maps.header = {"Mapper",         "mIoU", "Class-1 (outside)", "Class-2 (house, not room)",
                 "Class-3 (room)", "Avg",  "Class-3 IoU"};
  Table points;
  points.caption =
      "Point prediction error: distance from the predicted point to P_GT, metres (mean [95% "
      "bootstrap CI] over episodes of each episode's mean).";
  points.header = {"Model", "Error (m)"};
  for (const auto& [preset, lines] : results) {
    std::array<int64_t, 9> confusion{};
    bool has_maps = false;
    std::vector<double> errors;
    for (const EpisodeLine& l : lines) {
      if (l.metrics.map_confusion) {
        has_maps = true;
        for (int k = 0; k < 9; ++k) confusion[k] += (*l.metrics.map_confusion)[k];
      }
      if (l.metrics.point_error) errors.push_back(*l.metrics.point_error);
    }
    if (has_maps) {
      std::vector<std::string> row{mapper_label(preset), fixed(confusion_miou(confusion), 2)};
      double avg = 0;
      for (int c = 0; c < 3; ++c) {
        double total = 0;
        for (int k = 0; k < 3; ++k) total += static_cast<double>(confusion[c * 3 + k]);
        const double accuracy = total > 0 ? 100 * confusion[c * 3 + c] / total : 0;
        avg += accuracy / 3;
        row.push_back(fixed(accuracy, 2));
      }
      row.push_back(fixed(avg, 2));
      double room_predicted = 0, room_true = 0;
      for (int k = 0; k < 3; ++k) {
        room_predicted += static_cast<double>(confusion[k * 3 + 2]);
        room_true += static_cast<double>(confusion[2 * 3 + k]);
      }
      const double room_union = room_predicted + room_true - static_cast<double>(confusion[8]);
      row.push_back(fixed(room_union > 0 ? 100 * confusion[8] / room_union : 0, 2));
      maps.rows.push_back(row);
    }
    if (!errors.empty() && preset != "gtpoint+pointnav" && preset != "shortest-path")
      points.rows.push_back({paper_label(preset), format_estimate(bootstrap_mean(errors, 3))});
  }
  if (!maps.rows.empty()) write_table(maps, o.out, "table2");
  if (!points.rows.empty()) write_table(points, o.out, "point_error");
  write_file_atomic(fs::path(o.out) / "eval.json", json({{"command", command_line},
                                                         {"houses", o.houses},
                                                         {"episodes", o.episodes},
                                                         {"nav", o.nav},
                                                         {"seed", std::to_string(o.seed)},
                                                         {"presets", presets},
                                                         {"runs", runs},
                                                         {"summary", summary}})
                                                           .dump(2) +
                                                       "\n");
  std::printf(
      "\n%s\nwrote %s/table1.{md,csv,tex}, table1_types.*, table1_long.csv%s%s, eval.json\n",
      overall.markdown().c_str(), o.out.c_str(), maps.rows.empty() ? "" : ", table2.*",
      points.rows.empty() ? "" : ", point_error.*");
}

}  // namespace

void add_eval_command(CLI::App& app, const std::string& command_line) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Run several presets on the same episodes and write the paper's tables");
  cmd->add_option("--houses", o->houses, "directory of *.house.json plans")->required();
  cmd->add_option("--episodes", o->episodes, "episode file, FILE.json.gz")->required();
  cmd->add_option("--presets", o->presets, "comma-separated agent presets")->required();
  cmd->add_option("--out", o->out, "output directory: runs/<preset>/ and the tables")->required();
  cmd->add_option("--policy", o->policy,
                  "policy model file in place of every preset's or --nav policy's (a "
                  "fine-tuned one, `train policy --finetune-on`)");
  cmd->add_flag("--policy-sample,!--policy-greedy", o->policy_sample,
                "policies draw their action, seeded by the episode (the default, as "
                "habitat-baselines evaluates), or take the likeliest (--policy-greedy)");
  cmd->add_option("--nav", o->nav, "point navigator for every preset: planner, policy or oracle")
      ->capture_default_str();
  cmd->add_option("--renderer", o->renderer, "sensors: auto, gl or embree")->capture_default_str();
  cmd->add_option("--threads", o->threads, "episodes run in parallel, 1 to 256")
      ->capture_default_str();
  cmd->add_option("--max-episodes", o->max_episodes, "only the first N episodes")
      ->check(at_least(1));
  cmd->add_option("--seed", o->seed, "seed for stochastic agents")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--agent-timeout", o->agent_timeout_s,
                  "exec:COMMAND presets: seconds to wait for each reply (docs/agents.md)")
      ->capture_default_str();
  cmd->callback([o, command_line] { evaluate(*o, command_line); });
}

}  // namespace unscene
