#include "viewer/cli/houses_command.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "render/plan_image.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/house_generator.h"
#include "sim/house_stats.h"
#include "sim/io.h"
#include "sim/mp3d_scene.h"
#include "sim/plan_import.h"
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
  std::string import_plans;
  std::string format = "r2v";
  double scale = 0;
  std::string export_format;
};

// --import-plans DIR: every *.txt annotation in DIR (sorted) made into a plan of the split,
// each built once to check that it is one walkable house; a plan that is not is skipped
// with its reason. Exit 1 when none imports.
void import_plans(const HousesOptions& o) {
  const auto split = parse_split(o.split);
  if (!split) throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.format != "r2v") throw UsageError("--format must be r2v, not '" + o.format + "'");
  if (o.scale != 0 && !(o.scale >= 5 && o.scale <= 500))
    throw UsageError("--scale must be 0 (from the doors) or lie in [5, 500] px/m");
  if (o.out.empty()) throw UsageError("--out is required when importing plans");
  std::error_code ec;
  if (!std::filesystem::is_directory(o.import_plans, ec))
    throw Error(o.import_plans + ": not a directory of floor plans");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(o.import_plans, ec))
    if (entry.path().extension() == ".txt" && entry.is_regular_file())
      files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(o.import_plans + ": no *.txt floor plans");
  make_directories(o.out);
  PlanImportSettings settings;
  settings.pixels_per_metre = o.scale;
  int imported = 0, added = 0;
  std::vector<HousePlan> plans;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string id = "real-" + files[i].stem().string();
    try {
      PlanImportReport report;
      HousePlan plan = import_r2v_plan(read_file(files[i]), files[i].string(), id, *split,
                                       o.seed + i, settings, &report);
      if (const auto problem = walkability_problem(*House::build(plan)))
        throw Error(files[i].string() + ": cannot be made into a house: " + *problem);
      const std::filesystem::path base = std::filesystem::path(o.out) / id;
      save_house_plan(plan, base.string() + ".house.json");
      if (o.glb) write_glb(build_scene(plan), base.string() + ".glb");
      if (o.png) {
        write_plan_image(plan, base.string() + ".png");
        plans.push_back(plan);
      }
      std::printf(
          "%-12s %2d rooms, %2d doors (%d added, %d off every wall), %5.1f m2 at %.1f px/m%s%s\n",
          id.c_str(), report.rooms, report.doors, report.doors_added, report.doors_dropped,
          plan.floor_area(), report.pixels_per_metre,
          report.labels_outside ? ", labels outside the walls ignored" : "",
          report.unlabelled_rooms ? ", unlabelled spaces made rooms" : "");
      ++imported;
      added += report.doors_added;
    } catch (const Error& e) {
      std::printf("skipped: %s\n", e.what());
    }
  }
  if (o.png && !plans.empty()) write_plan_sheet(plans, std::filesystem::path(o.out) / "plans.png");
  std::printf("imported %d of %zu plans into %s (%d doors added)\n", imported, files.size(),
              o.out.c_str(), added);
  if (imported == 0) throw Error(o.import_plans + ": no plan could be imported");
}

// --export mp3d: each generated house as a Habitat scene folder in Matterport3D's layout.
void export_scenes(const HousesOptions& o) {
  if (o.export_format != "mp3d")
    throw UsageError("--export must be mp3d, not '" + o.export_format + "'");
  const auto split = parse_split(o.split);
  if (!split) throw UsageError("--split must be train, val or test, not '" + o.split + "'");
  if (o.count < 1) throw UsageError("--count must be at least 1");
  if (o.out.empty()) throw UsageError("--out is required when exporting scenes");
  make_directories(o.out);
  Progress progress("scenes", o.count);
  for (int i = 0; i < o.count; ++i) {
    const HousePlan plan = generate_house(*split, o.seed, i);
    export_mp3d_scene(*House::build(plan), o.out);
    progress.advance();
  }
  progress.finish();
  std::cout << "wrote " << o.count << " " << o.split
            << " houses as Habitat MP3D scene folders (<scene>/<scene>.glb, .house, .navmesh) to "
            << o.out << "\n";
}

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
  cmd->add_option("--import-plans", options->import_plans,
                  "import the real floor plans (*.txt) of DIR instead of generating houses");
  cmd->add_option("--format", options->format, "format of --import-plans: r2v (Raster-to-Vector)")
      ->capture_default_str();
  cmd->add_option("--scale", options->scale,
                  "pixels a metre of the imported plans; 0 takes it from each plan's doors")
      ->capture_default_str();
  cmd->add_option("--export", options->export_format,
                  "write the generated houses as Habitat scene folders instead: mp3d "
                  "(docs/scenes.md)");
  cmd->callback([options] {
    if (!options->export_format.empty()) {
      if (!options->import_plans.empty() || !options->stats.empty())
        throw UsageError("--export does not go with --import-plans or --stats");
      export_scenes(*options);
      return;
    }
    if (!options->import_plans.empty()) {
      import_plans(*options);
      return;
    }
    if (!options->stats.empty()) {
      std::cout << format_house_stats(compute_house_stats(load_house_plans(options->stats)));
      return;
    }
    generate(*options);
  });
}

}  // namespace unscene
