#include "sim/roomnav_dataset.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/io.h"
#include "sim/motion.h"
#include "sim/rounding.h"

namespace unscene {
namespace {

using json = nlohmann::ordered_json;  // written in this order
using parsed = nlohmann::json;        // read

json vec3_json(const Vec3& v) {
  return json::array({round_to(v.x(), 4), round_to(v.y(), 4), round_to(v.z(), 4)});
}

[[noreturn]] void fail(const std::string& source, const std::string& episode,
                       const std::string& field, const std::string& problem) {
  throw Error(source + ": episode " + episode + ": field '" + field + "' " + problem);
}

const parsed& field(const parsed& object, const char* key, const std::string& path,
                    const std::string& source, const std::string& episode) {
  const auto it = object.find(key);
  if (it == object.end()) fail(source, episode, path, "is missing");
  return *it;
}

double number(const parsed& v, const std::string& path, const std::string& source,
              const std::string& episode) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    fail(source, episode, path, "must be a finite number");
  return v.get<double>();
}

Vec3 vec3(const parsed& v, const std::string& path, const std::string& source,
          const std::string& episode) {
  if (!v.is_array() || v.size() != 3)
    fail(source, episode, path, "must be three numbers [x, y, z]");
  return {number(v[0], path, source, episode), number(v[1], path, source, episode),
          number(v[2], path, source, episode)};
}

}  // namespace

std::string roomnav_room_name(RoomType type) {
  std::string name(name_of(type));
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

std::optional<RoomType> parse_roomnav_room_name(const std::string& name) {
  std::string ours = name;
  std::replace(ours.begin(), ours.end(), ' ', '_');
  return parse_room_type(ours);
}

Rect roomnav_room_box(const std::array<double, 4>& a) {
  return {{std::min(a[0], a[2]), std::min(a[1], a[3])},
          {std::max(a[0], a[2]), std::max(a[1], a[3])}};
}

std::string roomnav_episodes_to_json(const std::vector<Episode>& episodes, const HouseSet& houses) {
  json list = json::array();
  for (const Episode& e : episodes) {
    const House& house = houses.get(e.scene_id);
    json goals = json::array(), room_ids = json::array();
    for (const RoomGoal& g : e.goals) {
      const Rect box = bounding_rect(house.plan().rooms.at(g.room_id).polygon);
      // Centre +- size / 2 with Habitat's negative z size, as the fork computed it.
      const double cx = box.center().x(), cz = box.center().y();
      const double sx = box.width(), sz = -box.depth();
      goals.push_back(
          {{"position", vec3_json(g.position)},
           {"radius", g.radius},
           {"room_aabb", json::array({round_to(cx - sx / 2, 4), round_to(cz + sz / 2, 4),
                                      round_to(cx + sx / 2, 4), round_to(cz - sz / 2, 4)})},
           {"room_name", roomnav_room_name(g.room_type)}});
      room_ids.push_back(g.room_id);
    }
    std::string scene_id = e.scene_id;
    if (houses.is_habitat_scene(e.scene_id)) {
      const std::filesystem::path glb = houses.source_files(e.scene_id).front();
      scene_id = (glb.parent_path().filename() / glb.filename()).string();
    }
    const auto q = yaw_to_quaternion(e.start_yaw);
    list.push_back({{"episode_id", e.episode_id},
                    {"scene_id", scene_id},
                    {"start_position", vec3_json(e.start_position)},
                    {"start_rotation", json::array({q[0], q[1], q[2], q[3]})},
                    {"goals", goals},
                    {"start_room", nullptr},
                    {"shortest_paths", nullptr},
                    {"info",
                     {{"geodesic_distance", round_to(e.geodesic_distance, 4)},
                      {"target_room_type", std::string(name_of(e.target))},
                      {"aim_position", vec3_json(e.aim_position)},
                      {"goal_room_ids", room_ids}}}});
  }
  std::string text = "{\"episodes\": [\n";
  for (size_t i = 0; i < list.size(); ++i)
    text += list[i].dump() + (i + 1 < list.size() ? ",\n" : "\n");
  return text + "]}\n";
}

void save_roomnav_episodes(const std::vector<Episode>& episodes, const HouseSet& houses,
                           const std::filesystem::path& path) {
  write_file_atomic(path, gzip_compress(roomnav_episodes_to_json(episodes, houses)));
}

bool is_roomnav_v1(const parsed& file) {
  const parsed& list = file["episodes"];
  if (list.empty()) return false;
  const parsed& first = list[0];
  return first.is_object() && first.contains("goals") && first["goals"].is_array() &&
         !first["goals"].empty() && first["goals"][0].is_object() &&
         first["goals"][0].contains("room_aabb");
}

std::vector<Episode> roomnav_episodes_from_json(const parsed& j, const std::string& source) {
  std::vector<Episode> out;
  const parsed& list = j["episodes"];
  for (size_t i = 0; i < list.size(); ++i) {
    const parsed& item = list[i];
    std::string label = "#" + std::to_string(i);
    if (item.is_object() && item.contains("episode_id")) {
      const parsed& id = item["episode_id"];
      label = id.is_string() ? id.get<std::string>() : id.is_number_integer() ? id.dump() : label;
    }
    if (!item.is_object()) fail(source, label, "", "must be an object");
    Episode e;
    e.episode_id = label;
    const parsed& scene = field(item, "scene_id", "scene_id", source, label);
    if (!scene.is_string()) fail(source, label, "scene_id", "must be a string");
    // Habitat's scene ids are glb paths; the house id is the glb's stem.
    const std::filesystem::path scene_path(scene.get<std::string>());
    e.scene_id =
        scene_path.extension() == ".glb" ? scene_path.stem().string() : scene_path.string();
    e.start_position = vec3(field(item, "start_position", "start_position", source, label),
                            "start_position", source, label);
    const parsed& rotation = field(item, "start_rotation", "start_rotation", source, label);
    if (!rotation.is_array() || rotation.size() != 4)
      fail(source, label, "start_rotation", "must be a quaternion [x, y, z, w]");
    std::array<double, 4> q{};
    for (size_t k = 0; k < 4; ++k) q[k] = number(rotation[k], "start_rotation", source, label);
    const auto yaw = quaternion_to_yaw(q);
    if (!yaw) fail(source, label, "start_rotation", "is not a unit rotation about +Y");
    e.start_yaw = *yaw;
    const parsed& info = field(item, "info", "info", source, label);
    if (!info.is_object()) fail(source, label, "info", "must be an object");
    e.geodesic_distance =
        number(field(info, "geodesic_distance", "info.geodesic_distance", source, label),
               "info.geodesic_distance", source, label);
    const parsed& goals = field(item, "goals", "goals", source, label);
    if (!goals.is_array() || goals.empty())
      fail(source, label, "goals", "must be a non-empty list");
    const parsed* room_ids = info.contains("goal_room_ids") ? &info["goal_room_ids"] : nullptr;
    if (room_ids && (!room_ids->is_array() || room_ids->size() != goals.size()))
      fail(source, label, "info.goal_room_ids", "must list one room id per goal");
    for (size_t g = 0; g < goals.size(); ++g) {
      const std::string path = "goals[" + std::to_string(g) + "]";
      if (!goals[g].is_object()) fail(source, label, path, "must be an object");
      RoomGoal goal;
      goal.position = vec3(field(goals[g], "position", path + ".position", source, label),
                           path + ".position", source, label);
      const parsed& radius = goals[g].contains("radius") ? goals[g]["radius"] : parsed();
      goal.radius =
          radius.is_null() ? kSuccessMargin : number(radius, path + ".radius", source, label);
      const parsed& box = field(goals[g], "room_aabb", path + ".room_aabb", source, label);
      if (!box.is_array() || box.size() != 4)
        fail(source, label, path + ".room_aabb", "must be four numbers [x0, z0, x1, z1]");
      std::array<double, 4> a{};
      for (size_t k = 0; k < 4; ++k) a[k] = number(box[k], path + ".room_aabb", source, label);
      const Rect r = roomnav_room_box(a);
      if (!(r.width() > 0 && r.depth() > 0))
        fail(source, label, path + ".room_aabb", "is an empty box");
      const parsed& name = field(goals[g], "room_name", path + ".room_name", source, label);
      if (!name.is_string()) fail(source, label, path + ".room_name", "must be a string");
      const auto type = parse_roomnav_room_name(name.get<std::string>());
      if (!type || !is_target(*type))
        fail(source, label, path + ".room_name",
             "names no RoomNav target room '" + name.get<std::string>() + "'");
      goal.room_type = *type;
      goal.room_id = -1;
      if (room_ids) {
        if (!(*room_ids)[g].is_number_integer())
          fail(source, label, "info.goal_room_ids", "must be integers");
        goal.room_id = (*room_ids)[g].get<int>();
      }
      if (g > 0 && goal.room_type != e.goals.front().room_type)
        fail(source, label, path + ".room_name", "differs from the first goal's room");
      e.goals.push_back(goal);
    }
    e.target = e.goals.front().room_type;
    e.aim_position = info.contains("aim_position")
                         ? vec3(info["aim_position"], "info.aim_position", source, label)
                         : e.goals.front().position;
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace unscene
