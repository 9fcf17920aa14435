// A house ready for episodes: its plan, scene, navmesh, navigable grid and top-down maps,
// built once and shared read-only by every episode and thread. HouseSet loads them by id, on
// first use, from a directory of plans, from Habitat scene folders (sim/mp3d_scene.h), or
// from a scene-dataset file listing scene paths.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "sim/distance_field.h"
#include "sim/navmesh.h"
#include "sim/scene.h"
#include "sim/topdown.h"

namespace unscene {

struct House {
  Scene scene;
  NavMesh navmesh;
  NavigableGrid grid;
  TopDownMaps topdown;

  const HousePlan& plan() const { return scene.plan; }
  static std::unique_ptr<House> build(const HousePlan& plan);
  // From a built or loaded scene; the navmesh is built with Recast when not given.
  static std::unique_ptr<House> from_scene(Scene scene, std::optional<NavMesh> navmesh = {});
};

class HouseSet {
 public:
  // `path`: a directory of `*.house.json` plans and/or Habitat scene folders, one scene
  // folder, or a scene-dataset file (one scene folder or glb path a line, relative to the
  // file; `#` starts a comment). Throws Error naming the path when it is none of these.
  explicit HouseSet(std::filesystem::path path);

  // Ids of every plan in the directory, sorted.
  std::vector<std::string> ids() const;
  bool has(const std::string& id) const;
  // The house with this id, built on first use; throws Error for an unknown id or a bad plan.
  const House& get(const std::string& id) const;
  const std::filesystem::path& dir() const { return dir_; }
  // A Habitat scene rather than one of our plans.
  bool is_habitat_scene(const std::string& id) const { return scenes_.count(id) > 0; }
  // The files a house is made from (its plan, or its glb, .house and .navmesh), for hashing.
  std::vector<std::filesystem::path> source_files(const std::string& id) const;

 private:
  std::filesystem::path dir_;
  std::vector<std::string> ids_;
  std::map<std::string, std::filesystem::path> scenes_;  // scene id -> folder or glb
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::shared_ptr<std::once_flag>> once_;
  mutable std::map<std::string, std::unique_ptr<House>> built_;
};

}  // namespace unscene
