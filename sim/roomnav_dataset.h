// Episode datasets in the layout of the paper's first author's RoomNav fork of habitat-api
// (dataset type `RoomNav-v1`, docs/scenes.md): gzipped JSON `{"episodes": [...]}` whose goals
// are RoomGoals `{position, radius, room_aabb, room_name}`, `room_aabb` being
// [x0, z0, x1, z1] of the goal room's region box on the floor and `room_name` Habitat's
// category name ("living room"); `scene_id` is the scene's glb path as Habitat takes it.
// The fork built its boxes from region centres and sizes, and Habitat reports region sizes
// negative along z, so its z pair comes either way round: readers take min and max.
// load_episodes (sim/episode.h) reads these files too, telling them by their goals.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "sim/episode.h"
#include "sim/house.h"

namespace unscene {

// Habitat's region category name of a target type ("dining room") and back (either
// spelling, "dining room" or "dining_room").
std::string roomnav_room_name(RoomType type);
std::optional<RoomType> parse_roomnav_room_name(const std::string& name);

// A floor box from a RoomNav-v1 `room_aabb`, min and max taken explicitly.
Rect roomnav_room_box(const std::array<double, 4>& room_aabb);

// The JSON text. Goal boxes come from the houses' room polygons, written as the fork wrote
// them ([x_min, z_min, x_max, z_max], which is centre +- size / 2 with Habitat's negative z
// size). scene_id is `<scene>/<scene>.glb` for Habitat scenes, the house id otherwise. Our
// own fields (target type, aim point, goal room ids) go into `info`, which the fork keeps
// as it is.
std::string roomnav_episodes_to_json(const std::vector<Episode>& episodes, const HouseSet& houses);
void save_roomnav_episodes(const std::vector<Episode>& episodes, const HouseSet& houses,
                           const std::filesystem::path& path);

// Whether an episode file, parsed and of the form {"episodes": [...]}, is RoomNav-v1: its
// first goal has a room_aabb. episodes_from_json (sim/episode.h) tells the layouts apart so.
bool is_roomnav_v1(const nlohmann::json& file);

// The episodes of such a RoomNav-v1 file; errors name the source, episode and field. Episodes
// from the fork itself have no room ids (room_id -1: check_episodes_against_houses then
// requires the goal to lie in a room of its type) and aim at their first goal.
std::vector<Episode> roomnav_episodes_from_json(const nlohmann::json& file,
                                                const std::string& source);

}  // namespace unscene
