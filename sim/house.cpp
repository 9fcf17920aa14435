#include "sim/house.h"

#include <algorithm>

#include "sim/error.h"

namespace unscene {

std::unique_ptr<House> House::build(const HousePlan& plan) {
  Scene scene = build_scene(plan);
  NavMesh navmesh = NavMesh::build(scene);
  NavigableGrid grid = NavigableGrid::from_navmesh(navmesh);
  TopDownMaps topdown = build_topdown(scene, navmesh);
  return std::unique_ptr<House>(
      new House{std::move(scene), std::move(navmesh), std::move(grid), std::move(topdown)});
}

HouseSet::HouseSet(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir_, ec)) throw Error(dir_.string() + ": not a directory");
  const std::string suffix = ".house.json";
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      ids_.push_back(name.substr(0, name.size() - suffix.size()));
  }
  std::sort(ids_.begin(), ids_.end());
  for (const std::string& id : ids_) once_[id] = std::make_shared<std::once_flag>();
}

std::vector<std::string> HouseSet::ids() const { return ids_; }

bool HouseSet::has(const std::string& id) const { return once_.count(id) > 0; }

const House& HouseSet::get(const std::string& id) const {
  const auto flag = once_.find(id);
  if (flag == once_.end()) throw Error(dir_.string() + ": no house plan '" + id + "'");
  std::call_once(*flag->second, [&] {
    auto house = House::build(load_house_plan(dir_ / (id + ".house.json")));
    std::lock_guard<std::mutex> lock(mutex_);
    built_[id] = std::move(house);
  });
  std::lock_guard<std::mutex> lock(mutex_);
  return *built_.at(id);
}

}  // namespace unscene
