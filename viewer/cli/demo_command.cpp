#include "viewer/cli/demo_command.h"

#include <cstdio>
#include <iostream>

#include "sim/episode_generator.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "viewer/run/mpi_world.h"
#include "viewer/run/run_driver.h"

namespace unscene {
namespace {

// The embedded default job: a few validation houses, RoomNav episodes in them, the
// project's best agent without oracles (the anticipation mapper and its point predictor,
// shipped, and the depth planner) with records, metrics, a summary and a video per episode
// whose bottom row shows its belief maps.
void run_demo(const std::string& out, int houses, int episodes, int threads) {
  const std::filesystem::path root(out);
  const std::filesystem::path house_dir = root / "houses";
  make_directories(house_dir);
  std::printf("generating %d validation houses in %s\n", houses, house_dir.c_str());
  for (int i = 0; i < houses; ++i) {
    const HousePlan plan = generate_house(Split::val, 7, i);
    save_house_plan(plan, house_dir / (plan.id + ".house.json"));
  }
  const HouseSet set(house_dir);
  const std::filesystem::path episode_file = root / "val.json.gz";
  save_episodes(generate_episodes(set, set.ids(), episodes, 1), episode_file);
  std::printf("wrote %d episodes to %s\n", episodes, episode_file.c_str());

  RunConfig config;
  config.houses = house_dir;
  config.episodes = episode_file;
  config.out = root / "run-anticipation";
  config.agent = {"anticipation+pointpred+pointnav", "planner"};
  config.threads = threads;
  config.video = true;
  config.renderer = "gl";
  config.command = "unscene demo --out " + out;
  // The demo's run is its own: one left by other code or other settings is replaced, not
  // refused (once the new one is complete, as every replacement).
  config.force = true;
  std::fflush(stdout);  // before the progress bar on stderr
  const RunSummary s = run_episodes(config);
  if (!MpiWorld::get().root()) return;  // under mpirun, rank 0 reports
  std::printf(
      "\nanticipation+pointpred+pointnav (the anticipation mapper, --nav planner): %d "
      "episodes  success %.3f  SPL %.3f\n",
      s.episodes, s.success, s.spl);
  std::printf("\nsummary: %s\n", (config.out / "summary.md").c_str());
  std::printf("videos:\n");
  for (const auto& e : load_episodes(episode_file))
    std::printf("  %s\n", (config.out / "episodes" / e.episode_id / "video.mp4").c_str());
  std::printf(
      "\nPlay a video with any player (ffplay, mpv, VLC), step through the episodes in a browser "
      "with\n"
      "  build/bin/unscene view %s --port 8080   (then open http://localhost:8080/)\n"
      "or draw one again at 2x with\n"
      "  build/bin/unscene render %s --episode 0 --scale 2 --frames --out /tmp/frames\n",
      config.out.c_str(), config.out.c_str());
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto out = std::make_shared<std::string>("demo-out");
  auto houses = std::make_shared<int>(4);
  auto episodes = std::make_shared<int>(8);
  auto threads = std::make_shared<int>(2);
  CLI::App* cmd = app.add_subcommand(
      "demo", "Run the embedded default job: houses, episodes, the agent, videos");
  cmd->add_option("--out", *out, "output directory")->capture_default_str();
  cmd->add_option("--houses", *houses, "number of houses")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--episodes", *episodes, "number of episodes")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", *threads, "episodes in parallel")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->callback([=] { run_demo(*out, *houses, *episodes, *threads); });
}

}  // namespace unscene
