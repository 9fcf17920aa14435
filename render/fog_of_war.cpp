#include "render/fog_of_war.h"

#include <cmath>

namespace unscene {

FogOfWar::FogOfWar(const EmbreeScene& scene, const MapGrid& grid, FogSettings settings)
    : scene_(scene), grid_(grid), settings_(settings), seen_(grid.size(), 0) {}

void FogOfWar::reset() { std::fill(seen_.begin(), seen_.end(), 0); }

bool FogOfWar::seen_at(const Vec2& xz) const {
  const Cell c = grid_.world_to_cell(xz);
  return grid_.in_bounds(c) && seen_[grid_.index(c)];
}

void FogOfWar::update(const Pose& pose, std::vector<uint32_t>* first_seen) {
  const double half = settings_.hfov_deg * M_PI / 360.0;
  const int rays =
      static_cast<int>(std::ceil(2 * half * settings_.range / grid_.metres_per_cell)) + 1;
  const Vec3 origin(pose.position.x(), pose.position.y() + settings_.ray_height, pose.position.z());
  const double step = 0.5 * grid_.metres_per_cell;
  for (int i = 0; i < rays; ++i) {
    const double yaw = pose.yaw - half + 2 * half * i / (rays - 1);
    const Vec3 direction(-std::sin(yaw), 0, -std::cos(yaw));
    const double reach = scene_.cast(origin, direction, settings_.range);
    for (double t = 0; t <= reach; t += step) {
      const Cell c =
          grid_.world_to_cell(origin.x() + t * direction.x(), origin.z() + t * direction.z());
      if (!grid_.in_bounds(c)) continue;
      uint8_t& cell = seen_[grid_.index(c)];
      if (!cell && first_seen) first_seen->push_back(static_cast<uint32_t>(grid_.index(c)));
      cell = 1;
    }
  }
}

}  // namespace unscene
