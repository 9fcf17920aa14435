#include "sim/house.h"

#include <algorithm>
#include <sstream>

#include "sim/error.h"
#include "sim/io.h"
#include "sim/mp3d_scene.h"

namespace unscene {

std::unique_ptr<House> House::build(const HousePlan& plan) { return from_scene(build_scene(plan)); }

std::unique_ptr<House> House::from_scene(Scene scene, std::optional<NavMesh> navmesh) {
  NavMesh nav = navmesh ? std::move(*navmesh) : NavMesh::build(scene);
  NavigableGrid grid = NavigableGrid::from_navmesh(nav);
  TopDownMaps topdown = build_topdown(scene, nav);
  return std::unique_ptr<House>(
      new House{std::move(scene), std::move(nav), std::move(grid), std::move(topdown)});
}

namespace {

// The scene paths listed in a scene-dataset file, relative to its directory.
std::vector<std::filesystem::path> scene_dataset_entries(const std::filesystem::path& file) {
  std::istringstream in(read_file(file));
  std::vector<std::filesystem::path> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = line.substr(0, line.find('#'));
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    line = line.substr(first, line.find_last_not_of(" \t\r") - first + 1);
    std::filesystem::path p(line);
    if (p.is_relative()) p = file.parent_path() / p;
    if (!find_habitat_scene(p))
      throw Error(file.string() + ":" + std::to_string(number) + ": '" + line +
                  "' is not a Habitat scene folder or glb");
    out.push_back(p);
  }
  if (out.empty()) throw Error(file.string() + ": lists no scenes");
  return out;
}

}  // namespace

HouseSet::HouseSet(std::filesystem::path path) : dir_(std::move(path)) {
  std::error_code ec;
  // Kept by the path it was found under (its folder, or its glb), to find it again.
  auto add_scene = [&](const HabitatScenePaths& scene, const std::filesystem::path& where) {
    if (scenes_.count(scene.name))
      throw Error(dir_.string() + ": two scenes named '" + scene.name + "'");
    scenes_[scene.name] = where;
    ids_.push_back(scene.name);
  };
  if (std::filesystem::is_regular_file(dir_, ec) && dir_.extension() != ".glb") {
    for (const auto& entry : scene_dataset_entries(dir_))
      add_scene(*find_habitat_scene(entry), entry);
  } else if (const auto scene = find_habitat_scene(dir_)) {
    add_scene(*scene, dir_);
  } else {
    if (!std::filesystem::is_directory(dir_, ec))
      throw Error(dir_.string() + ": not a directory of houses or Habitat scenes");
    const std::string suffix = ".house.json";
    std::vector<std::filesystem::path> folders;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
        ids_.push_back(name.substr(0, name.size() - suffix.size()));
      else if (entry.is_directory(ec))
        folders.push_back(entry.path());
    }
    std::sort(folders.begin(), folders.end());
    for (const auto& folder : folders)
      if (const auto scene = find_habitat_scene(folder)) {
        if (std::find(ids_.begin(), ids_.end(), scene->name) != ids_.end())
          throw Error(folder.string() + ": scene '" + scene->name +
                      "' has the id of a house plan beside it");
        add_scene(*scene, folder);
      }
  }
  std::sort(ids_.begin(), ids_.end());
  for (const std::string& id : ids_) once_[id] = std::make_shared<std::once_flag>();
}

std::vector<std::string> HouseSet::ids() const { return ids_; }

bool HouseSet::has(const std::string& id) const { return once_.count(id) > 0; }

std::vector<std::filesystem::path> HouseSet::source_files(const std::string& id) const {
  if (!has(id)) throw Error(dir_.string() + ": no house '" + id + "'");
  const auto scene = scenes_.find(id);
  if (scene == scenes_.end()) return {dir_ / (id + ".house.json")};
  const HabitatScenePaths paths = *find_habitat_scene(scene->second);
  std::vector<std::filesystem::path> out = {paths.glb, paths.house};
  if (!paths.navmesh.empty()) out.push_back(paths.navmesh);
  return out;
}

const House& HouseSet::get(const std::string& id) const {
  const auto flag = once_.find(id);
  if (flag == once_.end()) throw Error(dir_.string() + ": no house plan '" + id + "'");
  std::call_once(*flag->second, [&] {
    const auto scene = scenes_.find(id);
    auto house = scene == scenes_.end() ? House::build(load_house_plan(dir_ / (id + ".house.json")))
                                        : load_habitat_house(*find_habitat_scene(scene->second));
    std::lock_guard<std::mutex> lock(mutex_);
    built_[id] = std::move(house);
  });
  std::lock_guard<std::mutex> lock(mutex_);
  return *built_.at(id);
}

}  // namespace unscene
