#include "sim/episode_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>

#include "sim/error.h"
#include "sim/log.h"
#include "sim/random.h"

namespace unscene {

std::vector<RoomCells> room_cells(const House& house) {
  const MapGrid& grid = house.grid.grid();
  std::vector<RoomCells> out(house.plan().rooms.size());
  for (size_t r = 0; r < house.plan().rooms.size(); ++r) {
    const Polygon& polygon = house.plan().rooms[r].polygon;
    const Rect box = bounding_rect(polygon);
    const Cell lo = grid.world_to_cell(box.min), hi = grid.world_to_cell(box.max);
    for (int row = std::max(0, lo.row); row <= std::min(grid.rows - 1, hi.row); ++row)
      for (int col = std::max(0, lo.col); col <= std::min(grid.cols - 1, hi.col); ++col) {
        const Cell cell{row, col};
        if (!house.grid.navigable(cell)) continue;
        const Vec2 p = grid.cell_to_world(cell);
        if (!contains(polygon, p)) continue;
        out[r].cells.push_back(grid.index(cell));
        out[r].margin.push_back(static_cast<float>(distance_to_boundary(polygon, p)));
      }
  }
  return out;
}

namespace {

struct Nearest {
  int cell = -1;
  double distance = kUnreachable;
};

// The cell of `room` at least `margin` inside with the smallest field distance.
Nearest nearest_cell(const RoomCells& room, const DistanceField& field, double margin) {
  Nearest best;
  for (size_t i = 0; i < room.cells.size(); ++i) {
    if (room.margin[i] < margin) continue;
    const double d = field.at_index(room.cells[i]);
    if (d < best.distance) best = {room.cells[i], d};
  }
  return best;
}

Vec3 cell_point(const House& house, int cell) {
  const MapGrid& grid = house.grid.grid();
  const Vec2 xz = grid.cell_to_world({cell / grid.cols, cell % grid.cols});
  const Vec3 p(xz.x(), house.grid.height(), xz.y());
  return house.navmesh.snap(p).value_or(p);
}

// The goals in the rooms of `target` that `field` (from the start) reaches, nearest first,
// and the aim point in the nearest of them; nullopt when it reaches none.
struct TargetGoals {
  std::vector<RoomGoal> goals;
  Vec3 aim;
};
std::optional<TargetGoals> target_goals(const House& house, const std::vector<RoomCells>& cells,
                                        const DistanceField& field, RoomType target,
                                        const EpisodeSettings& s) {
  const auto& rooms = house.plan().rooms;
  std::vector<std::pair<double, RoomGoal>> goals;
  int nearest_room = -1;
  Nearest best;
  for (size_t r = 0; r < rooms.size(); ++r) {
    if (rooms[r].type != target) continue;
    const Nearest n = nearest_cell(cells[r], field, s.success_margin);
    if (n.cell < 0 || n.distance == kUnreachable) continue;
    goals.push_back(
        {n.distance, {cell_point(house, n.cell), s.success_margin, static_cast<int>(r), target}});
    if (n.distance < best.distance) best = n, nearest_room = static_cast<int>(r);
  }
  if (nearest_room < 0) return std::nullopt;
  std::sort(goals.begin(), goals.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  float deepest = 0;
  for (float m : cells[nearest_room].margin) deepest = std::max(deepest, m);
  const Nearest aim =
      nearest_cell(cells[nearest_room], field, std::min<double>(s.aim_margin, deepest));
  TargetGoals out;
  for (const auto& g : goals) out.goals.push_back(g.second);
  out.aim = cell_point(house, aim.cell);
  return out;
}

}  // namespace

TargetLocator::TargetLocator(const House& house, RoomType target, const EpisodeSettings& settings)
    : house_(house), target_(target), settings_(settings), cells_(room_cells(house)) {}

std::optional<TargetPoints> TargetLocator::from(const Vec3& position) const {
  const DistanceField field = DistanceField::from_point(house_.grid, position);
  const std::optional<TargetGoals> found = target_goals(house_, cells_, field, target_, settings_);
  if (!found) return std::nullopt;
  return TargetPoints{found->goals.front().position, found->aim};
}

Episode make_episode(const House& house, const Vec3& start, double yaw, RoomType target,
                     const std::string& episode_id, const EpisodeSettings& s) {
  const auto& rooms = house.plan().rooms;
  auto refuse = [&](const std::string& rule, const std::string& why) {
    throw Error(rule + ": " + why);
  };
  char where[64];
  std::snprintf(where, sizeof where, "(%.2f, %.2f)", start.x(), start.z());
  if (!is_target(target))
    refuse("target type", std::string(name_of(target)) +
                              " is never a target (bathroom, bedroom, dining_room, kitchen, "
                              "living_room)");
  std::vector<std::string> present;
  for (const Room& room : rooms)
    if (is_target(room.type) &&
        std::find(present.begin(), present.end(), std::string(name_of(room.type))) == present.end())
      present.push_back(std::string(name_of(room.type)));
  std::sort(present.begin(), present.end());
  if (std::find(present.begin(), present.end(), std::string(name_of(target))) == present.end()) {
    std::string has;
    for (const std::string& p : present) has += (has.empty() ? "" : ", ") + p;
    refuse("target type present", "house " + house.plan().id + " has no " +
                                      std::string(name_of(target)) + " (it has " +
                                      (has.empty() ? "no target rooms" : has) + ")");
  }
  const std::optional<Vec3> snapped = house.navmesh.snap(start);
  const double off =
      snapped ? std::hypot(snapped->x() - start.x(), snapped->z() - start.z()) : kUnreachable;
  if (!snapped || off > 0.05) {
    char far[64];
    std::snprintf(far, sizeof far, "%.2f m", off);
    refuse("start on the navmesh",
           std::string(where) + " is not navigable" +
               (snapped ? std::string(" (the nearest navigable point is ") + far + " away)"
                        : std::string(" (no navigable point near it)")));
  }
  const Vec3 from = *snapped;
  if (house.scene.in_room_of_type(from, target, 0))
    refuse("start outside the target type",
           std::string(where) + " is in a " + std::string(name_of(target)) + " already");

  const DistanceField field = DistanceField::from_point(house.grid, from);
  const std::optional<TargetGoals> found = target_goals(house, room_cells(house), field, target, s);
  const double l =
      found ? house.navmesh.geodesic_distance(from, found->goals.front().position) : kUnreachable;
  if (!found || !std::isfinite(l))
    refuse("target reachable",
           "no " + std::string(name_of(target)) + " is reachable from " + where);

  Episode e;
  e.episode_id = episode_id;
  e.scene_id = house.plan().id;
  e.start_position = from;
  e.start_yaw = yaw;
  e.target = target;
  e.goals = found->goals;
  e.geodesic_distance = l;
  e.aim_position = found->aim;
  return e;
}

std::vector<Episode> generate_episodes(const HouseSet& houses,
                                       const std::vector<std::string>& house_ids, int count,
                                       uint64_t seed, const EpisodeSettings& s) {
  if (house_ids.empty()) throw Error(houses.dir().string() + ": no houses to make episodes in");
  Rng rng(mix64(seed ^ 0xE915D0DEull));
  std::array<int, kNumTargetTypes> used{};
  std::map<std::string, std::vector<RoomCells>> cells_of;
  std::vector<Episode> episodes;
  int failures_in_a_row = 0;
  for (size_t k = 0; static_cast<int>(episodes.size()) < count; ++k) {
    const std::string& id = house_ids[k % house_ids.size()];
    const House& house = houses.get(id);
    if (!cells_of.count(id)) cells_of[id] = room_cells(house);
    const std::vector<RoomCells>& cells = cells_of[id];
    const auto& rooms = house.plan().rooms;

    // The least-used target type this house has; ties broken at random.
    std::vector<RoomType> present;
    for (const Room& room : rooms)
      if (is_target(room.type) &&
          std::find(present.begin(), present.end(), room.type) == present.end())
        present.push_back(room.type);
    std::sort(present.begin(), present.end());
    rng.shuffle(present);
    std::stable_sort(present.begin(), present.end(),
                     [&](RoomType a, RoomType b) { return used[index_of(a)] < used[index_of(b)]; });

    bool made = false;
    for (RoomType target : present) {
      for (int attempt = 0; attempt < s.attempts_per_episode && !made; ++attempt) {
        const Vec3 start = house.navmesh.random_point(rng);
        if (house.scene.in_room_of_type(start, target, 0)) continue;
        const DistanceField field = DistanceField::from_point(house.grid, start);
        std::optional<TargetGoals> found = target_goals(house, cells, field, target, s);
        if (!found) continue;
        const Vec3 goal = found->goals.front().position;
        const double l = house.navmesh.geodesic_distance(start, goal);
        if (!(l >= s.min_geodesic && l <= s.max_geodesic)) continue;
        const double euclidean = (goal - start).norm();
        const double ratio = l / std::max(euclidean, 1e-6);
        if (ratio < s.straight_ratio && rng.uniform() > 20 * (ratio - 0.98) * (ratio - 0.98))
          continue;

        Episode e;
        e.episode_id = std::to_string(episodes.size());
        e.scene_id = id;
        e.start_position = start;
        e.start_yaw = rng.uniform(-M_PI, M_PI);
        e.target = target;
        e.goals = std::move(found->goals);
        e.geodesic_distance = l;
        e.aim_position = found->aim;
        episodes.push_back(std::move(e));
        ++used[index_of(target)];
        made = true;
      }
      if (made) break;
    }
    if (made) {
      failures_in_a_row = 0;
    } else if (++failures_in_a_row > static_cast<int>(2 * house_ids.size())) {
      throw Error(houses.dir().string() +
                  ": cannot make RoomNav episodes in these houses (no start "
                  "4 to 45 m from a target room)");
    } else {
      log(Module::sim)
          .warn("house {}: no episode found after {} attempts per type", id,
                s.attempts_per_episode);
    }
  }
  return episodes;
}

}  // namespace unscene
