#include "viewer/cli/task_commands.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <tuple>

#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/roomnav_dataset.h"
#include "viewer/cli/cli_options.h"
#include "viewer/run/mpi_world.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/render_episode.h"

namespace unscene {
namespace {

std::string preset_list() {
  std::string list;
  for (const auto& name : preset_names()) list += (list.empty() ? "" : ", ") + name;
  return list;
}

struct EpisodesOptions {
  std::string houses;
  std::string scene_dataset;
  std::string split;
  int count = 100;
  uint64_t seed = 0;
  std::string out;
  std::string format = "unscene";
};

// --houses DIR or --scene-dataset FILE, exactly one; both resolve through HouseSet.
std::string houses_source(const std::string& houses, const std::string& scene_dataset) {
  if (houses.empty() == scene_dataset.empty())
    throw UsageError("give one of --houses DIR and --scene-dataset FILE");
  return houses.empty() ? scene_dataset : houses;
}

void make_episodes(const EpisodesOptions& o) {
  const auto split = parse_split(o.split);
  if (!split) throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.count < 1) throw UsageError("--count must be at least 1");
  if (o.format != "unscene" && o.format != "roomnav-v1")
    throw UsageError("--format must be unscene or roomnav-v1, not '" + o.format + "'");
  const std::string source = houses_source(o.houses, o.scene_dataset);
  const HouseSet houses(source);
  if (houses.ids().empty()) throw Error(source + ": no *.house.json plans or Habitat scenes");
  for (const std::string& id : houses.ids()) {
    // Habitat scenes are split by the dataset's scene lists, not by a field of their own.
    if (houses.is_habitat_scene(id)) continue;
    const std::filesystem::path path = houses.dir() / (id + ".house.json");
    const HousePlan plan = load_house_plan(path);
    if (plan.split != *split)
      throw Error(path.string() + ": the plan records split '" + std::string(name_of(plan.split)) +
                  "', not '" + o.split + "'");
  }
  const auto episodes = generate_episodes(houses, houses.ids(), o.count, o.seed);
  if (o.format == "roomnav-v1")
    save_roomnav_episodes(episodes, houses, o.out);
  else
    save_episodes(episodes, o.out);
  int per_type[kNumTargetTypes] = {};
  double mean_l = 0;
  for (const Episode& e : episodes) ++per_type[index_of(e.target)], mean_l += e.geodesic_distance;
  std::printf("wrote %zu %s episodes over %zu houses to %s (mean l %.1f m;", episodes.size(),
              o.split.c_str(), houses.ids().size(), o.out.c_str(), mean_l / episodes.size());
  for (int t = 0; t < kNumTargetTypes; ++t)
    std::printf(" %s %d", std::string(name_of(static_cast<RoomType>(t))).c_str(), per_type[t]);
  std::printf(")\n");
}

}  // namespace

void add_episodes_command(CLI::App& app) {
  auto o = std::make_shared<EpisodesOptions>();
  CLI::App* cmd =
      app.add_subcommand("episodes", "Generate RoomNav episodes for a directory of houses");
  cmd->add_option("--houses", o->houses,
                  "directory of *.house.json plans and/or Habitat scene folders (docs/scenes.md)");
  cmd->add_option("--scene-dataset", o->scene_dataset,
                  "instead of --houses: a file listing Habitat scene folders or glbs, one a line");
  cmd->add_option("--split", o->split, "train, val or test; must match the plans")->required();
  cmd->add_option("--count", o->count, "number of episodes")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--seed", o->seed, "seed")->capture_default_str()->check(seed_check());
  cmd->add_option("--out", o->out, "output file, FILE.json.gz")->required();
  cmd->add_option("--format", o->format,
                  "unscene (docs/formats.md) or roomnav-v1 (the paper's RoomNav fork of "
                  "habitat-api, docs/scenes.md); either is read back by its content")
      ->capture_default_str();
  cmd->callback([o] { make_episodes(*o); });
}

namespace {

// "I/N" with 0 <= I < N; throws UsageError naming --shard otherwise.
std::pair<int, int> parse_shard(const std::string& text) {
  const auto refuse = [&] {
    return UsageError("--shard must be I/N with 0 <= I < N (e.g. 3/8), not '" + text + "'");
  };
  const auto number = [&](const std::string& digits) {
    if (digits.empty() || digits.size() > 6 ||
        !std::all_of(digits.begin(), digits.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      throw refuse();
    return std::stoi(digits);
  };
  const size_t slash = text.find('/');
  if (slash == std::string::npos) throw refuse();
  const int index = number(text.substr(0, slash)), count = number(text.substr(slash + 1));
  if (count < 1 || index >= count) throw refuse();
  return {index, count};
}

}  // namespace

void add_run_command(CLI::App& app, const std::string& command_line) {
  auto c = std::make_shared<RunConfig>();
  auto houses = std::make_shared<std::string>(), episodes = std::make_shared<std::string>(),
       out = std::make_shared<std::string>();
  CLI::App* cmd =
      app.add_subcommand("run", "Run an agent preset on episodes: records, metrics, summary");
  auto scene_dataset = std::make_shared<std::string>();
  cmd->add_option("--houses", *houses,
                  "directory of *.house.json plans and/or Habitat scene folders (docs/scenes.md)");
  cmd->add_option("--scene-dataset", *scene_dataset,
                  "instead of --houses: a file listing Habitat scene folders or glbs, one a line");
  cmd->add_option("--episodes", *episodes,
                  "episode file, FILE.json.gz (ours or RoomNav-v1, told apart by content)")
      ->required();
  cmd->add_option("--agent", c->agent.preset,
                  "agent preset (docs/paper.md): " + preset_list() +
                      "; or exec:COMMAND, an agent in any language (docs/agents.md)")
      ->required();
  cmd->add_option("--nav", c->agent.nav,
                  "point navigator: planner (depth, no ground truth), policy (the learned "
                  "PPO policy) or oracle (navmesh)")
      ->capture_default_str();
  cmd->add_option("--agent-timeout", c->agent.exec_timeout_s,
                  "exec:COMMAND agents: seconds to wait for each reply (docs/agents.md)")
      ->capture_default_str();
  cmd->add_option("--models", c->agent.models_dir,
                  "directory of model files (default: the shipped assets/models)");
  cmd->add_option("--mapper", c->agent.mapper, "mapper model file in place of the preset's");
  cmd->add_option("--point", c->agent.point, "point model file in place of the preset's");
  cmd->add_option("--policy", c->agent.policy,
                  "policy model file in place of the preset's or --nav policy's");
  cmd->add_flag("--policy-sample,!--policy-greedy", c->agent.policy_sample,
                "policies draw their action, seeded by the episode (the default, as "
                "habitat-baselines evaluates), or take the likeliest (--policy-greedy)");
  cmd->add_option("--out", *out, "run directory")->required();
  cmd->add_option("--max-episodes", c->max_episodes, "run only the first N episodes of the file")
      ->check(at_least(1));
  cmd->add_option("--threads", c->threads, "episodes run in parallel, 1 to 256")
      ->capture_default_str();
  cmd->add_option("--seed", c->seed, "seed for stochastic agents")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_flag("--resume", c->resume,
                "skip episodes a previous run of this directory and configuration completed");
  cmd->add_flag("--force", c->force,
                "replace a run of another configuration in --out (once the new one is complete)");
  cmd->add_option("--renderer", c->renderer,
                  "sensors: auto (gl for agents that see images), none, gl (OSMesa) or embree")
      ->capture_default_str();
  cmd->add_option("--resolution", c->resolution, "sensor width and height in pixels")
      ->capture_default_str();
  cmd->add_flag("--video", c->video, "write episodes/<id>/video.mp4, drawn from the record");
  cmd->add_flag("--frames", c->video_options.frames, "with --video, also the frames as PNGs");
  cmd->add_option("--fps", c->video_options.fps, "video frames per second")->capture_default_str();
  cmd->add_option("--crf", c->video_options.crf,
                  "x264 constant rate factor (quality; lower is better)")
      ->capture_default_str();
  cmd->add_option("--preset", c->video_options.preset, "x264 preset")->capture_default_str();
  auto shard = std::make_shared<std::string>();
  cmd->add_option("--shard", *shard,
                  "I/N: run shard I of N (1/N of the episodes, grouped by house); "
                  "`unscene merge` joins the shards (Slurm arrays; mpirun needs none)");
  cmd->callback([c, houses, scene_dataset, episodes, out, shard, command_line] {
    c->houses = houses_source(*houses, *scene_dataset);
    c->episodes = *episodes;
    c->out = *out;
    c->command = command_line;
    if (!shard->empty()) std::tie(c->shard_index, c->shard_count) = parse_shard(*shard);
    const RunSummary s = run_episodes(*c);
    if (!MpiWorld::get().root()) return;
    std::printf("%s: %d episodes  success %.3f  SPL %.3f\n", c->agent.preset.c_str(), s.episodes,
                s.success, s.spl);
    for (int t = 0; t < kNumTargetTypes; ++t)
      if (s.per_type[t].episodes > 0)
        std::printf("  %-12s %4d episodes  success %.3f  SPL %.3f\n",
                    std::string(name_of(static_cast<RoomType>(t))).c_str(), s.per_type[t].episodes,
                    s.per_type[t].success, s.per_type[t].spl);
    std::printf("  outcomes:");
    for (int o = 0; o < kNumOutcomes; ++o)
      if (s.outcomes[o] > 0)
        std::printf(" %s %d", std::string(name_of(static_cast<Outcome>(o))).c_str(), s.outcomes[o]);
    std::printf("\nwrote %s (summary.md, metrics.jsonl, episodes/%s)\n", c->out.string().c_str(),
                c->video ? "<id>/video.mp4" : "");
  });
}

void add_merge_command(CLI::App& app) {
  auto shards = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "merge", "Merge the shards of one run (run --shard I/N) into one run directory");
  cmd->add_option("shards", *shards, "the shards' run directories, every I of I/N once")
      ->required();
  cmd->add_option("--out", *out, "the merged run directory (absent or empty)")->required();
  cmd->callback([shards, out] {
    const std::vector<std::filesystem::path> dirs(shards->begin(), shards->end());
    const RunSummary s = merge_runs(dirs, *out);
    std::printf("merged %zu shards into %s: %d episodes  success %.3f  SPL %.3f\n", dirs.size(),
                out->c_str(), s.episodes, s.success, s.spl);
  });
}

}  // namespace unscene

namespace unscene {
namespace {

struct RenderOptions {
  std::string run_dir;
  std::string episode;
  std::string houses;
  std::string out;
  std::string layout = "default";
  VideoOptions video;
};

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd =
      app.add_subcommand("render", "Re-render an episode's video or frames from its record");
  cmd->add_option("run_dir", o->run_dir, "run directory")->required();
  cmd->add_option("--episode", o->episode, "episode id")->required();
  cmd->add_option("--out", o->out, "output directory (video.mp4, frame_NNNN.png)")->required();
  cmd->add_option("--houses", o->houses, "house plans (default: the run's, from run.json)");
  cmd->add_option("--scale", o->video.scale, "draw every panel at this multiple of its size")
      ->capture_default_str();
  cmd->add_option("--fps", o->video.fps, "video frames per second")->capture_default_str();
  cmd->add_option("--crf", o->video.crf, "x264 constant rate factor")->capture_default_str();
  cmd->add_option("--preset", o->video.preset, "x264 preset")->capture_default_str();
  cmd->add_flag("--frames", o->video.frames, "also write the frames as PNGs");
  cmd->add_flag(
      "--no-planner", [o](int64_t) { o->video.planner = false; },
      "leave out the planner's layer (its planned path and waypoint)");
  cmd->add_option("--layout", o->layout,
                  "panels: default, all, +NAME,-NAME (changes to the default) or NAME,NAME "
                  "(exactly these); NAME: rgb map ego status points crops beliefs depth occupancy")
      ->capture_default_str();
  cmd->callback([o] {
    try {
      o->video.layout = parse_frame_layout(o->layout);
    } catch (const Error& e) {
      throw UsageError(e.what());  // a bad option, as --scale's: exit 2, nothing written
    }
    check_video_options(o->video);
    const std::filesystem::path run(o->run_dir);
    int frames = 0;
    if (o->houses.empty()) {
      frames = render_episode(run, o->episode, o->video, o->out);
    } else {
      const EpisodeRecord record = load_run_record(run, o->episode);
      const HouseSet set(o->houses);
      frames = render_episode(run, o->episode, o->video,
                              record.topdown ? nullptr : &set.get(record.episode.scene_id), o->out);
    }
    std::printf("wrote %d frames to %s/video.mp4%s\n", frames, o->out.c_str(),
                o->video.frames ? " and frame_NNNN.png" : "");
  });
}

}  // namespace unscene
