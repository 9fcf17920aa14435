#include "sim/topdown.h"

#include <cmath>

#include "sim/distance_field.h"

namespace unscene {

TopDownMaps build_topdown(const Scene& scene, const NavMesh& navmesh, double metres_per_cell) {
  TopDownMaps maps;
  maps.grid = MapGrid::covering(bounding_rect(scene.plan.footprint), metres_per_cell, 0.5);
  const MapGrid& g = maps.grid;
  maps.room.assign(g.size(), -1);
  for (const Room& room : scene.plan.rooms) maps.room_types.push_back(room.type);
  for (size_t r = 0; r < scene.plan.rooms.size(); ++r) {
    const Polygon& polygon = scene.plan.rooms[r].polygon;
    const Rect box = bounding_rect(polygon);
    const Cell lo = g.world_to_cell(box.min), hi = g.world_to_cell(box.max);
    for (int row = std::max(0, lo.row); row <= std::min(g.rows - 1, hi.row); ++row)
      for (int col = std::max(0, lo.col); col <= std::min(g.cols - 1, hi.col); ++col)
        if (contains(polygon, g.cell_to_world({row, col})))
          maps.room[g.index({row, col})] = static_cast<int16_t>(r);
  }
  // The navigable grid rasterises the navmesh on its own bounds; resample it cell by cell.
  const NavigableGrid nav = NavigableGrid::from_navmesh(navmesh, metres_per_cell);
  maps.navigable.assign(g.size(), 0);
  for (int row = 0; row < g.rows; ++row)
    for (int col = 0; col < g.cols; ++col) {
      const Vec2 p = g.cell_to_world({row, col});
      const Cell c = nav.grid().world_to_cell(p);
      maps.navigable[g.index({row, col})] = nav.navigable(c);
    }
  return maps;
}

std::vector<uint8_t> TopDownMaps::class_map(RoomType target) const {
  std::vector<uint8_t> out(room.size(), kOutsideHouse);
  for (size_t i = 0; i < room.size(); ++i)
    if (room[i] >= 0) out[i] = room_types[room[i]] == target ? kInsideTarget : kInsideOther;
  return out;
}

uint8_t TopDownMaps::class_at(RoomType target, const Vec2& xz) const {
  const Cell c = grid.world_to_cell(xz);
  if (!grid.in_bounds(c)) return kOutsideHouse;
  const int16_t r = room[grid.index(c)];
  if (r < 0) return kOutsideHouse;
  return room_types[r] == target ? kInsideTarget : kInsideOther;
}

Vec2 ego_crop_point(const Pose& pose, int row, int col, const EgoCropSettings& s) {
  // Cell centres: row 0 is the farthest ahead, column 0 the farthest to the left.
  const double cell = s.size_m / s.cells;
  const double ahead = (s.cells / 2.0 - 0.5 - row) * cell;
  const double right = (col - (s.cells / 2.0 - 0.5)) * cell;
  const Vec3 f = pose.forward();
  const Vec2 forward(f.x(), f.z()), to_right(std::cos(pose.yaw), -std::sin(pose.yaw));
  return Vec2(pose.position.x(), pose.position.z()) + ahead * forward + right * to_right;
}

std::vector<uint8_t> ego_crop(const TopDownMaps& maps, RoomType target, const Pose& pose,
                              const EgoCropSettings& s) {
  std::vector<uint8_t> out(static_cast<size_t>(s.cells) * s.cells);
  for (int row = 0; row < s.cells; ++row)
    for (int col = 0; col < s.cells; ++col)
      out[static_cast<size_t>(row) * s.cells + col] =
          maps.class_at(target, ego_crop_point(pose, row, col, s));
  return out;
}

std::array<std::vector<uint8_t>, kNumTargetTypes> ego_crops(const TopDownMaps& maps,
                                                            const Pose& pose,
                                                            const EgoCropSettings& s) {
  std::array<std::vector<uint8_t>, kNumTargetTypes> out;
  for (int t = 0; t < kNumTargetTypes; ++t)
    out[t] = ego_crop(maps, static_cast<RoomType>(t), pose, s);
  return out;
}

}  // namespace unscene
