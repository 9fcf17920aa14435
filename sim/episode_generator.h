// RoomNav episode generation (docs/metrics.md gives the definitions). For each episode:
// a house (round robin), the target type least used so far among those the house has, a
// seeded random navigable start outside every room of that type, then one distance field
// from the start gives P_GT (the nearest navigable cell at least 0.2 m inside any room of
// the type), every room's own nearest point, and the aim point; l is Detour's geodesic
// distance to P_GT. Episodes with l outside [4, 45] m are redrawn; near-straight ones
// (l / Euclidean < 1.1) are kept at Habitat's reduced rate, 20 (ratio - 0.98)^2.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/episode.h"
#include "sim/house.h"

namespace unscene {

struct EpisodeSettings {
  double min_geodesic = 4;
  double max_geodesic = 45;
  double success_margin = kSuccessMargin;
  // Point-goal navigators aim at the nearest point this far inside P_GT's room (or as far
  // inside as the room allows), so that stopping within their goal radius is inside the
  // success region (docs/metrics.md).
  double aim_margin = 0.5;
  // Episodes with l / Euclidean below this are kept at Habitat's rate 20 (ratio - 0.98)^2;
  // 0 keeps them all.
  double straight_ratio = 1.1;
  int attempts_per_episode = 400;
};

// The navigable cells of each room and their distance inside the room's boundary.
struct RoomCells {
  std::vector<int> cells;
  std::vector<float> margin;
};
std::vector<RoomCells> room_cells(const House& house);

// P_GT and the aim point as seen from any navigable point, by the generator's rules: where
// the nearest room of the target type is from where an agent stands now. An agent that
// leaves the shortest path may come nearer to another room of the type than the one its
// episode names; `train collect --agent` labels each of its steps this way.
struct TargetPoints {
  Vec3 goal;  // P_GT: the nearest point at least the success margin inside a room of the type
  Vec3 aim;   // the aim point in that room
};
class TargetLocator {
 public:
  TargetLocator(const House& house, RoomType target, const EpisodeSettings& settings = {});
  // nullopt when no room of the type is reachable from `position`.
  std::optional<TargetPoints> from(const Vec3& position) const;

 private:
  const House& house_;
  RoomType target_;
  EpisodeSettings settings_;
  std::vector<RoomCells> cells_;
};

// One episode from a chosen start pose and target type (the web viewer's live episodes, made
// by a click on the map), under the generator's rules: the start on the navmesh (within 5 cm
// of it; it is snapped there), the target a target type that the house has, the start
// outside every room of that type, a room of it reachable; then P_GT, the goals, l and the aim
// point as generate_episodes makes them. l is not held to [min_geodesic, max_geodesic]: a
// chosen episode may be short or long. Its scene_id is the plan's id (a caller that knows the
// house by another id sets its own). Throws Error with one line naming the rule that fails
// ("start on the navmesh: ...").
Episode make_episode(const House& house, const Vec3& start, double yaw, RoomType target,
                     const std::string& episode_id, const EpisodeSettings& settings = {});

// Throws Error when a house cannot yield episodes after many attempts.
std::vector<Episode> generate_episodes(const HouseSet& houses,
                                       const std::vector<std::string>& house_ids, int count,
                                       uint64_t seed, const EpisodeSettings& settings = {});

}  // namespace unscene
