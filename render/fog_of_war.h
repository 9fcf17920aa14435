// Fog of war: the map cells the agent has seen, accumulated over an episode. Rays fan out
// over the camera's horizontal field of view at 0.5 m above the floor (low enough that
// beds, sofas, counters and walls stop them, high enough to see past chairs and under
// tables), up to 5 m (Habitat's visibility radius), and mark the cells they cross before
// their first hit. Rays are spaced so that at 5 m neighbouring rays are one cell apart.
#pragma once

#include <cstdint>
#include <vector>

#include "render/embree_scene.h"
#include "sim/map_grid.h"
#include "sim/motion.h"

namespace unscene {

struct FogSettings {
  double range = 5.0;
  double ray_height = 0.5;
  double hfov_deg = 90;
};

class FogOfWar {
 public:
  FogOfWar(const EmbreeScene& scene, const MapGrid& grid, FogSettings settings = {});
  void reset();
  // Marks the cells seen from the pose; appends to first_seen, when given, the index of each
  // cell marked for the first time (their union over the steps so far is seen()).
  void update(const Pose& pose, std::vector<uint32_t>* first_seen = nullptr);
  const std::vector<uint8_t>& seen() const { return seen_; }
  bool seen_at(const Vec2& xz) const;

 private:
  const EmbreeScene& scene_;
  MapGrid grid_;
  FogSettings settings_;
  std::vector<uint8_t> seen_;
};

}  // namespace unscene
