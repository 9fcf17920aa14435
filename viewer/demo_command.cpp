#include "viewer/demo_command.h"

#include <chrono>
#include <cstdio>
#include <iostream>

#include "render/plan_image.h"
#include "sim/house_generator.h"
#include "sim/house_stats.h"
#include "sim/io.h"
#include "sim/navmesh.h"
#include "sim/scene.h"
#include "sim/scene_glb.h"

namespace unscene {
namespace {

// Until the agent stack and the video writer exist, the demo makes a few validation houses,
// builds their scenes and navmeshes, and reports what it made.
void run_demo(const std::string& out, int count) {
  make_directories(out);
  std::vector<HousePlan> plans;
  std::printf("%-16s %5s %7s %6s %6s %9s %8s %8s\n", "house", "shape", "area_m2", "rooms", "doors",
              "triangles", "polygons", "islands");
  for (int i = 0; i < count; ++i) {
    const HousePlan plan = generate_house(Split::val, 7, i);
    const Scene scene = build_scene(plan);
    const NavMesh navmesh = NavMesh::build(scene);
    const std::filesystem::path base = std::filesystem::path(out) / plan.id;
    save_house_plan(plan, base.string() + ".house.json");
    write_glb(scene, base.string() + ".glb");
    write_plan_image(plan, base.string() + ".png");
    std::printf("%-16s %5s %7.1f %6zu %6zu %9zu %8d %8d\n", plan.id.c_str(), plan.shape.c_str(),
                plan.floor_area(), plan.rooms.size(), plan.doors.size(),
                scene.mesh.triangle_count(), navmesh.polygon_count(), navmesh.island_count());
    plans.push_back(plan);
  }
  std::cout << "\n" << format_house_stats(compute_house_stats(plans));
  std::cout << "\nWrote plans (.house.json), meshes (.glb) and top-down pictures (.png) to " << out
            << "\n";
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto out = std::make_shared<std::string>("demo-out");
  auto count = std::make_shared<int>(6);
  CLI::App* cmd = app.add_subcommand("demo", "Run the embedded default job");
  cmd->add_option("--out", *out, "output directory")->capture_default_str();
  cmd->add_option("--houses", *count, "number of houses")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->callback([out, count] { run_demo(*out, *count); });
}

}  // namespace unscene
