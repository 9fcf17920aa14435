// Habitat's scene folders, as Habitat lays out Matterport3D: `<scene>/<scene>.glb` (the mesh,
// Z-up), `<scene>.house` (MP3D's region annotations, sim/mp3d_house.h) and optionally
// `<scene>.navmesh` (sim/habitat_navmesh.h). A folder loads into the same House as our
// procedural plans: the Scene from the glb with room ids per triangle from the level-0
// regions' floor polygons (their boxes where a region has none), the NavMesh from the
// .navmesh when present (else built with Recast), then the navigable grid and top-down maps
// as for any house. Exporting one of our houses writes the same three files, so that the
// loader can be checked against the native build (docs/scenes.md).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "sim/house.h"
#include "sim/mp3d_house.h"

namespace unscene {

// The files of one scene folder. `navmesh` is empty when the folder has none.
struct HabitatScenePaths {
  std::string name;  // the glb's stem: the scene id
  std::filesystem::path glb;
  std::filesystem::path house;
  std::filesystem::path navmesh;
};

// The scene in `path`: a scene folder (holding `<folder>.glb`, or one glb beside a .house of
// the same stem) or the scene's glb itself; nullopt when `path` is neither.
std::optional<HabitatScenePaths> find_habitat_scene(const std::filesystem::path& path);

// The .house of one of our plans (regions, portals for doors and open walls, a floor surface
// and its vertices per room, a panorama per room), in MP3D's frame.
Mp3dHouse mp3d_house_of(const HousePlan& plan);

// Writes `out_dir/<id>/<id>.glb`, `.house` and `.navmesh` for the house.
void export_mp3d_scene(const House& house, const std::filesystem::path& out_dir);

// The heights (Habitat's y) of level 0's floor in a scene with several levels: from 0.5 m
// under its lowest region floor to 0.5 m under the nearest floor of another level above (or
// from 0.5 m over one below); nullopt when every region is on level 0.
std::optional<std::pair<double, double>> level0_heights(const Mp3dHouse& house);

// The Scene of a scene folder: mesh, materials, surfaces and room ids; the plan holds the
// level-0 regions as rooms (no walls, doors or furniture: the mesh has them). Errors name the
// file (a missing glb or .house, a glb tinygltf cannot read, a region without a floor).
Scene load_habitat_scene(const HabitatScenePaths& paths);
// The whole House, as HouseSet serves it. A Habitat navmesh of a scene with several levels
// keeps only level 0's polygons (NavMesh::keep_heights), as RoomNav uses level 0 only.
std::unique_ptr<House> load_habitat_house(const HabitatScenePaths& paths);

}  // namespace unscene
