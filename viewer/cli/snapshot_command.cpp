#include "viewer/cli/snapshot_command.h"

#include <cmath>
#include <cstdio>

#include "render/map_image.h"
#include "render/renderer.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "sim/mp3d_scene.h"
#include "sim/topdown.h"
#include "viewer/cli/cli_options.h"
#include "viewer/cli/pose_option.h"

namespace unscene {
namespace {

struct SnapshotOptions {
  std::string house;
  std::string position;
  double yaw_deg = 0;
  std::string out;
  std::string renderer = "gl";
  int resolution = 256;
  uint64_t seed = 0;
};

void snapshot(const SnapshotOptions& o) {
  if (o.renderer != "gl" && o.renderer != "embree")
    throw Error("unknown renderer '" + o.renderer + "' (known: gl, embree)");
  CameraSettings camera;
  camera.width = camera.height = o.resolution;
  check_camera(camera);
  check_pose_options(o.position, o.yaw_deg);
  // A plan file, or a Habitat scene folder or glb (docs/scenes.md).
  const auto scene = find_habitat_scene(o.house);
  const auto house = scene ? load_habitat_house(*scene) : House::build(load_house_plan(o.house));
  const Pose pose = chosen_pose(*house, o.house, o.position, o.yaw_deg, o.seed);
  auto renderer = make_renderer(o.renderer, house->scene, camera);
  Frame frame;
  renderer->render(pose, frame);
  const TopDownMaps& maps = house->topdown;
  const EgoCropSettings crop;
  make_directories(o.out);
  const std::filesystem::path out(o.out);
  write_png(rgb_image(frame), out / "rgb.png");
  write_png(depth_image(frame), out / "depth.png");
  write_png(topdown_image(maps, pose), out / "topdown.png");
  write_png(crops_image(ego_crops(maps, pose, crop), crop.cells), out / "crops.png");
  const auto room = house->scene.room_at(pose.position);
  std::printf(
      "pose (%.3f, %.3f, %.3f) yaw %.1f deg in %s; wrote rgb.png, depth.png, topdown.png, "
      "crops.png to %s\n",
      pose.position.x(), pose.position.y(), pose.position.z(), pose.yaw * 180 / M_PI,
      room ? std::string(name_of(house->plan().rooms[*room].type)).c_str() : "no room",
      o.out.c_str());
}

}  // namespace

void add_snapshot_command(CLI::App& app) {
  auto o = std::make_shared<SnapshotOptions>();
  CLI::App* cmd =
      app.add_subcommand("snapshot", "One pose's RGB, depth, top-down map and ego crops as PNGs");
  cmd->add_option("--house", o->house,
                  "house plan, FILE.house.json, or a Habitat scene folder or glb")
      ->required();
  cmd->add_option("--position", o->position,
                  "X,Y,Z on the navmesh (default: a seeded random navigable point)");
  cmd->add_option("--yaw", o->yaw_deg, "heading in degrees (0 faces -Z, 90 faces -X)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->add_option("--renderer", o->renderer, "gl (OSMesa) or embree")->capture_default_str();
  cmd->add_option("--resolution", o->resolution, "image width and height in pixels")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the random pose")
      ->capture_default_str()
      ->check(seed_check());
  cmd->callback([o] { snapshot(*o); });
}

}  // namespace unscene
