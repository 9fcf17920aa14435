#include "viewer/cli/houses_command.h"

#include <iostream>

#include "render/plan_image.h"
#include "sim/error.h"
#include "sim/house_generator.h"
#include "sim/house_stats.h"
#include "sim/io.h"
#include "sim/scene.h"
#include "sim/scene_glb.h"
#include "viewer/cli/cli_options.h"
#include "viewer/cli/progress.h"

namespace unscene {
namespace {

struct HousesOptions {
  std::string split = "train";
  int count = 10;
  uint64_t seed = 0;
  std::string out;
  bool glb = false;
  bool png = false;
  std::string stats;
};

void generate(const HousesOptions& o) {
  const auto split = parse_split(o.split);
  if (!split) throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.count < 1) throw UsageError("--count must be at least 1");
  if (o.out.empty()) throw UsageError("--out is required when generating houses");
  make_directories(o.out);
  Progress progress("houses", o.count);
  std::vector<HousePlan> plans;
  for (int i = 0; i < o.count; ++i) {
    const HousePlan plan = generate_house(*split, o.seed, i);
    const std::filesystem::path base = std::filesystem::path(o.out) / plan.id;
    save_house_plan(plan, base.string() + ".house.json");
    if (o.glb) write_glb(build_scene(plan), base.string() + ".glb");
    if (o.png) {
      write_plan_image(plan, base.string() + ".png");
      plans.push_back(plan);
    }
    progress.advance();
  }
  progress.finish();
  if (o.png) write_plan_sheet(plans, std::filesystem::path(o.out) / "plans.png");
  std::cout << "wrote " << o.count << " " << o.split << " house plans to " << o.out << "\n";
}

}  // namespace

void add_houses_command(CLI::App& app) {
  auto options = std::make_shared<HousesOptions>();
  CLI::App* cmd = app.add_subcommand("houses", "Generate procedural house plans (or --stats DIR)");
  cmd->add_option("--split", options->split, "train, val or test")->capture_default_str();
  cmd->add_option("--count", options->count, "number of houses")->capture_default_str();
  cmd->add_option("--seed", options->seed, "seed of the split's house stream")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--out", options->out, "output directory");
  cmd->add_flag("--glb", options->glb, "also write each built mesh as glTF binary");
  cmd->add_flag("--png", options->png,
                "also write a top-down picture of each plan, and plans.png with all of them");
  cmd->add_option("--stats", options->stats,
                  "print room statistics of the plans in DIR beside real-plan targets");
  cmd->callback([options] {
    if (!options->stats.empty()) {
      std::cout << format_house_stats(compute_house_stats(load_house_plans(options->stats)));
      return;
    }
    generate(*options);
  });
}

}  // namespace unscene
