// The house plan: the versioned, on-disk description of one procedural house
// (`<id>.house.json`, documented in docs/formats.md). Everything 3D is built from it
// deterministically (sim/scene.h). Rooms are regions of the floor; walls run along room
// boundaries (centred on them); doors and windows are openings in walls.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sim/geometry.h"
#include "sim/room_types.h"

namespace unscene {

constexpr int kHousePlanVersion = 1;

enum class Split { train, val, test };
std::string_view name_of(Split split);
std::optional<Split> parse_split(std::string_view name);

// A surface finish: `kind` picks the procedural texture (paint, tile, wood, carpet, stone,
// wallpaper, fabric, metal, plastic, porcelain, glass); `color` is linear RGB in [0, 1].
struct Material {
  std::string kind;
  Vec3 color = Vec3::Ones();
};

struct Room {
  RoomType type = RoomType::hallway;
  Polygon polygon;  // counter-clockwise, on wall centre lines
  Material floor;
  Material wall;
};

constexpr int kOutside = -1;

// A straight piece of room boundary between two rooms, or a room and the outside
// (room_b == kOutside). An open wall is a region boundary with nothing built on it, as
// between the parts of an open kitchen-dining-living space.
struct Wall {
  Vec2 a;
  Vec2 b;
  int room_a = 0;
  int room_b = kOutside;
  double thickness = 0.12;
  bool open = false;

  double length() const { return (b - a).norm(); }
  bool exterior() const { return room_b == kOutside; }
};

// A doorway (an opening without a leaf) in a wall.
struct Door {
  int wall = 0;
  Vec2 center;
  double width = 0.9;
  double height = 2.1;
};

struct Window {
  int wall = 0;
  Vec2 center;
  double width = 1.2;
  double sill_height = 0.9;
  double height = 1.2;
};

// A piece of furniture: a named shape (bed, sofa, table, ... ; see sim/scene.cpp) with an
// axis-aligned footprint. `size` is (width along x, height, depth along z) after rotation;
// `facing_deg` (0, 90, 180, 270) is the direction its front faces, as a yaw.
struct Furniture {
  std::string kind;
  int room = 0;
  Vec2 center;
  Vec3 size = Vec3::Ones();
  int facing_deg = 0;
  Material material;

  Rect footprint() const {
    const Vec2 half(size.x() / 2, size.z() / 2);
    return {center - half, center + half};
  }
};

struct HousePlan {
  int version = kHousePlanVersion;
  std::string id;
  Split split = Split::train;
  uint64_t seed = 0;
  std::string shape;  // footprint family: rectangle, L, T or U
  double wall_height = 2.6;
  Polygon footprint;  // outline of the house, on the exterior walls' centre lines
  std::vector<Room> rooms;
  std::vector<Wall> walls;
  std::vector<Door> doors;
  std::vector<Window> windows;
  std::vector<Furniture> furniture;

  double floor_area() const;
  // Rooms joined through a doorway or an open wall, without duplicates.
  std::vector<std::vector<int>> room_connections() const;
};

// Serialises with a fixed key order and millimetre-rounded coordinates, so the same plan
// always gives the same bytes.
std::string to_json_text(const HousePlan& plan);

// Parses and validates; `source` names the input in error messages.
HousePlan parse_house_plan(const std::string& text, const std::string& source);
HousePlan load_house_plan(const std::filesystem::path& path);
void save_house_plan(const HousePlan& plan, const std::filesystem::path& path);

// The first problem that makes a plan unusable (overlapping rooms, a room without a
// doorway, an opening off its wall, ...), or nullopt.
std::optional<std::string> find_plan_problem(const HousePlan& plan);

}  // namespace unscene
