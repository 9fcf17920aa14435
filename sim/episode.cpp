#include "sim/episode.h"

#include <nlohmann/json.hpp>

#include <cmath>

#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/house.h"
#include "sim/io.h"
#include "sim/motion.h"
#include "sim/roomnav_dataset.h"
#include "sim/rounding.h"

namespace unscene {
namespace {

using json = nlohmann::ordered_json;

json vec3_json(const Vec3& v) {
  return json::array({round_to(v.x(), 4), round_to(v.y(), 4), round_to(v.z(), 4)});
}

class Fields {
 public:
  Fields(const std::string& source, const std::string& episode)
      : where_(source + ": episode " + episode) {}
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw Error(where_ + ": field '" + field + "' " + problem);
  }
  const json& get(const json& object, const char* key, const std::string& path) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(path, "is missing");
    return *it;
  }
  double number(const json& object, const char* key, const std::string& path) const {
    const json& v = get(object, key, path);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(path, "must be a finite number");
    return v.get<double>();
  }
  std::string text(const json& object, const char* key, const std::string& path) const {
    const json& v = get(object, key, path);
    if (!v.is_string()) fail(path, "must be a string");
    return v.get<std::string>();
  }
  Vec3 vec3(const json& object, const char* key, const std::string& path) const {
    const json& v = get(object, key, path);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
      fail(path, "must be three numbers [x, y, z]");
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  }
  RoomType room_type(const json& object, const char* key, const std::string& path) const {
    const std::string name = text(object, key, path);
    const auto type = parse_room_type(name);
    if (!type) fail(path, "names an unknown room type '" + name + "'");
    return *type;
  }

 private:
  std::string where_;
};

}  // namespace

std::string episodes_to_json(const std::vector<Episode>& episodes) {
  json list = json::array();
  for (const Episode& e : episodes) {
    json goals = json::array();
    for (const RoomGoal& g : e.goals)
      goals.push_back({{"position", vec3_json(g.position)},
                       {"radius", g.radius},
                       {"room_id", g.room_id},
                       {"room_name", std::string(name_of(g.room_type))}});
    const auto q = yaw_to_quaternion(e.start_yaw);
    list.push_back({{"episode_id", e.episode_id},
                    {"scene_id", e.scene_id},
                    {"start_position", vec3_json(e.start_position)},
                    {"start_rotation", json::array({q[0], q[1], q[2], q[3]})},
                    {"goals", goals},
                    {"info",
                     {{"geodesic_distance", round_to(e.geodesic_distance, 4)},
                      {"target_room_type", std::string(name_of(e.target))},
                      {"target_room_index", index_of(e.target)},
                      {"aim_position", vec3_json(e.aim_position)}}}});
  }
  std::string text = "{\"episodes\": [\n";
  for (size_t i = 0; i < list.size(); ++i)
    text += list[i].dump() + (i + 1 < list.size() ? ",\n" : "\n");
  return text + "]}\n";
}

std::vector<Episode> episodes_from_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw Error(source + ": not valid JSON at byte " + std::to_string(e.byte));
  } catch (const json::exception& e) {
    // Numbers beyond a double (1e999) are out_of_range, not parse errors.
    const std::string what = e.what();
    throw Error(source + ": not valid JSON: " + what.substr(what.find("] ") + 2));
  }
  if (!j.is_object() || !j.contains("episodes") || !j["episodes"].is_array())
    throw Error(source + ": expected {\"episodes\": [...]}");
  // The RoomNav-v1 layout of the paper's first author (sim/roomnav_dataset.h), by content.
  if (is_roomnav_v1(j)) return roomnav_episodes_from_json(j, source);
  std::vector<Episode> out;
  const json& list = j["episodes"];
  for (size_t i = 0; i < list.size(); ++i) {
    const json& item = list[i];
    const std::string label =
        item.is_object() && item.contains("episode_id") && item["episode_id"].is_string()
            ? item["episode_id"].get<std::string>()
            : "#" + std::to_string(i);
    Fields f(source, label);
    if (!item.is_object()) f.fail("", "must be an object");
    Episode e;
    e.episode_id = f.text(item, "episode_id", "episode_id");
    e.scene_id = f.text(item, "scene_id", "scene_id");
    e.start_position = f.vec3(item, "start_position", "start_position");
    const json& rotation = f.get(item, "start_rotation", "start_rotation");
    if (!rotation.is_array() || rotation.size() != 4)
      f.fail("start_rotation", "must be a quaternion [x, y, z, w]");
    std::array<double, 4> q{};
    for (size_t k = 0; k < 4; ++k) {
      if (!rotation[k].is_number()) f.fail("start_rotation", "must be four numbers");
      q[k] = rotation[k].get<double>();
    }
    const auto yaw = quaternion_to_yaw(q);
    if (!yaw) f.fail("start_rotation", "is not a unit rotation about +Y");
    e.start_yaw = *yaw;
    const json& info = f.get(item, "info", "info");
    if (!info.is_object()) f.fail("info", "must be an object");
    e.geodesic_distance = f.number(info, "geodesic_distance", "info.geodesic_distance");
    e.target = f.room_type(info, "target_room_type", "info.target_room_type");
    if (!is_target(e.target)) f.fail("info.target_room_type", "is not a RoomNav target type");
    e.aim_position = f.vec3(info, "aim_position", "info.aim_position");
    const json& goals = f.get(item, "goals", "goals");
    if (!goals.is_array() || goals.empty()) f.fail("goals", "must be a non-empty list");
    for (size_t g = 0; g < goals.size(); ++g) {
      const std::string path = "goals[" + std::to_string(g) + "]";
      if (!goals[g].is_object()) f.fail(path, "must be an object");
      RoomGoal goal;
      goal.position = f.vec3(goals[g], "position", path + ".position");
      goal.radius = f.number(goals[g], "radius", path + ".radius");
      const json& room = f.get(goals[g], "room_id", path + ".room_id");
      if (!room.is_number_integer()) f.fail(path + ".room_id", "must be an integer");
      goal.room_id = room.get<int>();
      goal.room_type = f.room_type(goals[g], "room_name", path + ".room_name");
      if (goal.room_type != e.target)
        f.fail(path + ".room_name", "differs from the target room type");
      e.goals.push_back(goal);
    }
    out.push_back(std::move(e));
  }
  return out;
}

void save_episodes(const std::vector<Episode>& episodes, const std::filesystem::path& path) {
  write_file_atomic(path, gzip_compress(episodes_to_json(episodes)));
}

std::vector<Episode> load_episodes(const std::filesystem::path& path) {
  return episodes_from_json(gzip_decompress(read_file(path), path.string()), path.string());
}

void check_episodes_against_houses(const std::vector<Episode>& episodes, const HouseSet& houses,
                                   const std::string& source) {
  for (const Episode& e : episodes) {
    Fields f(source, e.episode_id);
    if (!houses.has(e.scene_id)) f.fail("scene_id", "names an unknown house '" + e.scene_id + "'");
    const House& house = houses.get(e.scene_id);
    if (!house.navmesh.is_navigable(e.start_position, 0.1))
      f.fail("start_position", "is off the navmesh");
    for (size_t g = 0; g < e.goals.size(); ++g) {
      const std::string path = "goals[" + std::to_string(g) + "]";
      const RoomGoal& goal = e.goals[g];
      if (goal.room_id == -1) {
        // A RoomNav-v1 goal from the fork names no room: its point must lie in one.
        if (!house.scene.in_room_of_type(goal.position, goal.room_type, 0))
          f.fail(path + ".position",
                 "is not in a room of type " + std::string(name_of(goal.room_type)));
      } else if (goal.room_id < 0 || goal.room_id >= static_cast<int>(house.plan().rooms.size()) ||
                 house.plan().rooms[goal.room_id].type != goal.room_type) {
        f.fail(path + ".room_id", "is not a room of type " + std::string(name_of(goal.room_type)));
      }
      if (!house.navmesh.is_navigable(goal.position, 0.1))
        f.fail(path + ".position", "is off the navmesh");
    }
    if (!house.navmesh.is_navigable(e.aim_position, 0.1))
      f.fail("info.aim_position", "is off the navmesh");
  }
}

}  // namespace unscene
