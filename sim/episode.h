// RoomNav episodes and their files: gzipped JSON in Habitat's layout
// (`{"episodes": [...]}`; docs/formats.md). Goals are the rooms of the target type, the
// nearest first; its position is P_GT and `info.geodesic_distance` is l.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sim/geometry.h"
#include "sim/motion.h"
#include "sim/room_types.h"

namespace unscene {

class HouseSet;

constexpr double kSuccessMargin = 0.2;  // metres inside the target room's boundary

struct RoomGoal {
  Vec3 position;                   // the nearest navigable point of this room's shrunk region
  double radius = kSuccessMargin;  // the inward margin success requires
  int room_id = 0;                 // -1: not named (RoomNav-v1 files of the paper's fork)
  RoomType room_type = RoomType::bathroom;
};

struct Episode {
  std::string episode_id;
  std::string scene_id;  // the house id: <houses>/<scene_id>.house.json
  Vec3 start_position = Vec3::Zero();
  double start_yaw = 0;
  RoomType target = RoomType::bathroom;
  std::vector<RoomGoal> goals;       // every room of the target type, nearest (P_GT) first
  double geodesic_distance = 0;      // l
  Vec3 aim_position = Vec3::Zero();  // where point-goal navigators are sent (docs/metrics.md)

  const Vec3& goal_position() const { return goals.front().position; }
  Pose start_pose() const { return {start_position, start_yaw}; }
};

std::string episodes_to_json(const std::vector<Episode>& episodes);
// Parses and checks every field; errors name the source, the episode and the field. Text in
// the RoomNav-v1 layout (sim/roomnav_dataset.h) is recognised and read as such.
std::vector<Episode> episodes_from_json(const std::string& text, const std::string& source);

void save_episodes(const std::vector<Episode>& episodes, const std::filesystem::path& path);
std::vector<Episode> load_episodes(const std::filesystem::path& path);

// Checks episodes against their houses: known scene ids, positions on the navmesh, goals
// inside rooms of the target type. Throws Error naming the file, episode and field.
void check_episodes_against_houses(const std::vector<Episode>& episodes, const HouseSet& houses,
                                   const std::string& source);

}  // namespace unscene
