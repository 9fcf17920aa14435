// A house ready for episodes: its plan, scene, navmesh, navigable grid and top-down maps,
// built once and shared read-only by every episode and thread. HouseSet loads them by id from a
// directory of plans, on first use.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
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
};

class HouseSet {
 public:
  // Throws Error when `dir` is not a directory.
  explicit HouseSet(std::filesystem::path dir);

  // Ids of every plan in the directory, sorted.
  std::vector<std::string> ids() const;
  bool has(const std::string& id) const;
  // The house with this id, built on first use; throws Error for an unknown id or a bad plan.
  const House& get(const std::string& id) const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::vector<std::string> ids_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::shared_ptr<std::once_flag>> once_;
  mutable std::map<std::string, std::unique_ptr<House>> built_;
};

}  // namespace unscene
