#include "viewer/figures/room_priors.h"

namespace unscene {

RoomPriors room_priors(const std::vector<HousePlan>& plans, int cells) {
  RoomPriors p;
  p.cells = cells;
  for (auto& d : p.density) d.assign(static_cast<size_t>(cells) * cells, 0);
  for (const HousePlan& plan : plans) {
    const Room* kitchen = nullptr;
    for (const Room& room : plan.rooms)
      if (room.type == RoomType::kitchen) kitchen = &room;
    if (!kitchen) continue;
    ++p.houses;
    const Rect box = bounding_rect(plan.footprint);
    const Rect k = bounding_rect(kitchen->polygon);
    const Vec2 centre = (box.min + box.max) / 2, kc = (k.min + k.max) / 2;
    // Mirror so that the kitchen is left (small x) and at the bottom (large z: rows grow
    // downwards in the figure).
    const bool flip_x = kc.x() > centre.x(), flip_z = kc.y() < centre.y();
    for (int row = 0; row < cells; ++row)
      for (int col = 0; col < cells; ++col) {
        double u = (col + 0.5) / cells, v = (row + 0.5) / cells;
        if (flip_x) u = 1 - u;
        if (flip_z) v = 1 - v;
        const Vec2 q(box.min.x() + u * box.width(), box.min.y() + v * box.depth());
        for (const Room& room : plan.rooms)
          if (is_target(room.type) && contains(room.polygon, q)) {
            p.density[index_of(room.type)][static_cast<size_t>(row) * cells + col] += 1;
            break;
          }
      }
  }
  if (p.houses)
    for (auto& d : p.density)
      for (float& v : d) v /= p.houses;
  return p;
}

Eigen::Vector2d RoomPriors::centroid(RoomType type) const {
  const auto& d = density[index_of(type)];
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double total = 0;
  for (int row = 0; row < cells; ++row)
    for (int col = 0; col < cells; ++col) {
      const double w = d[static_cast<size_t>(row) * cells + col];
      sum += w * Eigen::Vector2d(col + 0.5, row + 0.5);
      total += w;
    }
  return total > 0 ? Eigen::Vector2d(sum / total) : Eigen::Vector2d(cells / 2.0, cells / 2.0);
}

Eigen::Vector2i RoomPriors::peak(RoomType type) const {
  const auto& d = density[index_of(type)];
  size_t best = 0;
  for (size_t i = 1; i < d.size(); ++i)
    if (d[i] > d[best]) best = i;
  return {static_cast<int>(best % cells), static_cast<int>(best / cells)};
}

}  // namespace unscene
