#include "agent/completion_data.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "sim/episode_frame.h"
#include "sim/topdown.h"

namespace unscene {
namespace {

constexpr double kTurn = 10 * M_PI / 180;
constexpr double kStep = 0.25;

double yaw_towards(const Vec3& from, const Vec3& to) {
  // Habitat's forward at yaw 0 is -Z: forward = (-sin yaw, 0, -cos yaw).
  return std::atan2(-(to.x() - from.x()), -(to.z() - from.z()));
}

std::vector<uint8_t> quantised(const std::vector<float>& v) {
  std::vector<uint8_t> out(v.size());
  for (size_t i = 0; i < v.size(); ++i)
    out[i] = static_cast<uint8_t>(std::lround(std::clamp(v[i], 0.f, 1.f) * 255));
  return out;
}

}  // namespace

std::vector<Pose> walk_along(const std::vector<Vec3>& path, double start_yaw) {
  std::vector<Pose> poses;
  if (path.empty()) return poses;
  Pose pose{path.front(), start_yaw};
  poses.push_back(pose);
  for (size_t i = 1; i < path.size(); ++i) {
    const Vec3 target = path[i];
    const double length =
        Vec2(target.x() - pose.position.x(), target.z() - pose.position.z()).norm();
    if (length < 1e-6) continue;
    const double want = yaw_towards(pose.position, target);
    while (std::abs(wrap_angle(want - pose.yaw)) > kTurn / 2) {
      pose.yaw = wrap_angle(pose.yaw + (wrap_angle(want - pose.yaw) > 0 ? kTurn : -kTurn));
      poses.push_back(pose);
    }
    const Vec3 from = pose.position;
    const int steps = static_cast<int>(std::floor(length / kStep));
    for (int s = 1; s <= steps; ++s) {
      pose.position = from + (target - from) * (s * kStep / length);
      poses.push_back(pose);
    }
    pose.position = target;
  }
  return poses;
}

void observe_topdown(const House& house, const Pose& pose, const Pose& start,
                     const std::vector<int>& room_class, const SyntheticViewSettings& s, Rng& rng,
                     EvidenceMap& map) {
  const TopDownMaps& maps = house.topdown;
  const MapGrid& grid = maps.grid;
  const EpisodeFrame frame(start);
  const double half_fov = s.hfov_deg * M_PI / 360;
  const int rays = static_cast<int>(std::ceil(2 * half_fov * s.range_m / s.ray_spacing_m)) + 1;
  const double march = grid.metres_per_cell;
  auto evidence_at = [&](int room) {
    const int truth = room < 0 ? kNoRoomEvidence : evidence_class(maps.room_types[room]);
    if (rng.bernoulli(s.point_noise))
      return s.confusion.empty() ? rng.uniform_int(0, kEvidenceClasses - 1)
                                 : static_cast<int>(rng.weighted(s.confusion[truth]));
    return room < 0 ? kNoRoomEvidence : room_class[room];
  };
  for (int r = 0; r < rays; ++r) {
    const double angle = -half_fov + 2 * half_fov * r / (rays - 1);  // positive: to the right
    const double yaw = pose.yaw - angle;
    const Vec2 direction(-std::sin(yaw), -std::cos(yaw));
    const double cos_angle = std::cos(angle);
    int last_room = -1;
    for (double t = march; t <= s.range_m / cos_angle; t += march) {
      const Vec2 xz = Vec2(pose.position.x(), pose.position.z()) + t * direction;
      const Cell c = grid.world_to_cell(xz);
      if (!grid.in_bounds(c)) break;
      const int index = grid.index(c);
      const Eigen::Vector2d point = frame.from_world(Vec3(xz.x(), 0, xz.y()));
      if (!maps.navigable[index]) {
        // A wall belongs to the room the ray crossed to reach it, as a rendered wall counts
        // for the room it faces.
        const int room = last_room >= 0 ? last_room : maps.room[index];
        map.add_point(point, true, evidence_at(room));
        break;
      }
      last_room = maps.room[index];
      if (t * cos_angle >= s.min_ahead_m) map.add_point(point, false, evidence_at(last_room));
    }
  }
}

void synthesize_completion_samples(const House& house, const SyntheticViewSettings& s, Rng& rng,
                                   std::vector<CompletionSample>& out) {
  assert(s.confusion.empty() || s.confusion.size() == kEvidenceClasses);
  const size_t rooms = house.topdown.room_types.size();
  EvidenceMap map;
  for (int trajectory = 0; trajectory < s.trajectories_per_house; ++trajectory) {
    std::vector<Vec3> path;
    for (int attempt = 0; attempt < 20 && path.empty(); ++attempt) {
      const Vec3 a = house.navmesh.random_point(rng);
      const Vec3 b = house.navmesh.random_point(rng, house.navmesh.island_of(a));
      const ShortestPath p = house.navmesh.shortest_path(a, b);
      if (!p.points.empty() && p.geodesic_distance >= s.min_path_m) path = p.points;
    }
    if (path.empty()) continue;
    const std::vector<Pose> poses = walk_along(path, rng.uniform(-M_PI, M_PI));
    std::vector<int> room_class(rooms);
    for (size_t i = 0; i < rooms; ++i) {
      const int truth = evidence_class(house.topdown.room_types[i]);
      if (!s.confusion.empty())
        room_class[i] = static_cast<int>(rng.weighted(s.confusion[truth]));
      else
        room_class[i] =
            rng.bernoulli(s.room_mislabel) ? rng.uniform_int(0, kNoRoomEvidence - 1) : truth;
    }
    std::vector<size_t> picks;
    for (int k = 0; k < s.samples_per_trajectory; ++k)
      picks.push_back(static_cast<size_t>(rng.uniform_int(0, static_cast<int>(poses.size()) - 1)));
    std::sort(picks.begin(), picks.end());
    map.reset();
    const Pose& start = poses.front();
    const EpisodeFrame frame(start);
    size_t next_pick = 0;
    for (size_t t = 0; t < poses.size() && next_pick < picks.size(); ++t) {
      observe_topdown(house, poses[t], start, room_class, s, rng, map);
      for (; next_pick < picks.size() && picks[next_pick] == t; ++next_pick) {
        CompletionSample sample;
        sample.input = quantised(
            map.ego_input(frame.from_world(poses[t].position), frame.compass(poses[t].yaw)));
        sample.crops = ego_crops(house.topdown, poses[t]);
        out.push_back(std::move(sample));
      }
    }
  }
}

}  // namespace unscene
