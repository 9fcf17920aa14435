// Top-down maps of a house on one MapGrid (5 cm cells by default): navigable cells from the
// navmesh, the room of every cell, and per target type the paper's 3-class map
// (0 outside the house, 1 inside but not in a room of type r, 2 in a room of type r).
// Egocentric crops resample a class map around the agent, heading up.
#pragma once

#include <array>
#include <vector>

#include "sim/map_grid.h"
#include "sim/motion.h"
#include "sim/navmesh.h"
#include "sim/scene.h"

namespace unscene {

enum MapClass : uint8_t { kOutsideHouse = 0, kInsideOther = 1, kInsideTarget = 2 };

struct TopDownMaps {
  MapGrid grid;
  std::vector<uint8_t> navigable;    // 1 where the cell centre is on the navmesh
  std::vector<int16_t> room;         // room index per cell, -1 outside the house
  std::vector<RoomType> room_types;  // per room index

  // The 3-class map for target type r.
  std::vector<uint8_t> class_map(RoomType target) const;
  uint8_t class_at(RoomType target, const Vec2& xz) const;
};

TopDownMaps build_topdown(const Scene& scene, const NavMesh& navmesh,
                          double metres_per_cell = 0.05);

// Egocentric crops (docs/maps.md): size_m x size_m around the agent, `cells` x `cells`,
// the agent at the centre facing up (row 0 is ahead of it, column 0 to its left).
struct EgoCropSettings {
  double size_m = 26;
  int cells = 64;
};

// The world point (x, z) that crop cell (row, col) samples.
Vec2 ego_crop_point(const Pose& pose, int row, int col, const EgoCropSettings& settings = {});

// One crop of the 3-class map of `target`: nearest-cell sampling, class 0 off the grid.
std::vector<uint8_t> ego_crop(const TopDownMaps& maps, RoomType target, const Pose& pose,
                              const EgoCropSettings& settings = {});

// The five target types' crops, in type order.
std::array<std::vector<uint8_t>, kNumTargetTypes> ego_crops(const TopDownMaps& maps,
                                                            const Pose& pose,
                                                            const EgoCropSettings& settings = {});

}  // namespace unscene
