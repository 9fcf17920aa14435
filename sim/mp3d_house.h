// Matterport3D's `.house` annotation files (ASCII 1.1), as Habitat's MP3D scene folders hold
// them: an H line whose counts say how many lines of each kind follow, then L levels,
// R regions, P portals, S surfaces, V vertices, P panoramas, I images, C categories,
// O objects and E segments, in that order. Portal and panorama lines both begin with P, so
// the file is read by the counts, never by the letter. Coordinates stay in MP3D's Z-up frame
// here; sim/mp3d_scene.h converts them. Images, categories, objects and segments are counted
// and checked but not kept.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sim/geometry.h"
#include "sim/room_types.h"

namespace unscene {

struct Mp3dBox {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
};

struct Mp3dLevel {
  int region_count = 0;
  std::string label = "-";
  Vec3 position = Vec3::Zero();
  Mp3dBox box;
};

struct Mp3dRegion {
  int level = 0;
  char label = '-';  // a bathroom, b bedroom, d dining room, k kitchen, l living room, ...
  Vec3 position = Vec3::Zero();
  Mp3dBox box;
  double height = 0;
};

// A doorway or opening between two regions.
struct Mp3dPortal {
  int region0 = 0;
  int region1 = 0;
  std::string label = "door";
  Mp3dBox box;
};

// A region's floor polygon: its vertices are the V lines that name it, counter-clockwise
// seen from above (+Z).
struct Mp3dSurface {
  int region = 0;
  std::string label = "floor";
  Vec3 position = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  Mp3dBox box;
};

struct Mp3dVertex {
  int surface = 0;
  std::string label = "-";
  Vec3 position = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
};

struct Mp3dPanorama {
  std::string name;
  int region = 0;
  Vec3 position = Vec3::Zero();
};

struct Mp3dHouse {
  std::string name;
  std::string label = "-";
  Mp3dBox box;
  std::vector<Mp3dLevel> levels;
  std::vector<Mp3dRegion> regions;
  std::vector<Mp3dPortal> portals;
  std::vector<Mp3dSurface> surfaces;
  std::vector<Mp3dVertex> vertices;
  std::vector<Mp3dPanorama> panoramas;
  // Counted on the H line and checked line by line, but not kept.
  int image_count = 0;
  int category_count = 0;
  int object_count = 0;
  int segment_count = 0;

  // Region `r`'s floor polygon in MP3D (x, y), from its first surface with at least three
  // vertices; empty when it has none.
  std::vector<Vec2> region_polygon(int region) const;
};

// MP3D's region label for a room type and back. Labels without a type of ours (family room,
// stairs, porch, ...) map as docs/scenes.md tables; nullopt means "not a room" (outdoor,
// balcony, porch, junk, no label).
char mp3d_label_of(RoomType type);
std::optional<RoomType> room_type_of_mp3d_label(char label);

// Parses the text; errors name `source` and the line.
Mp3dHouse parse_mp3d_house(const std::string& text, const std::string& source);
Mp3dHouse load_mp3d_house(const std::filesystem::path& path);
// The text with the H counts taken from the vectors (images, categories, objects and
// segments must be zero: their lines are not kept).
std::string mp3d_house_text(const Mp3dHouse& house);
void save_mp3d_house(const Mp3dHouse& house, const std::filesystem::path& path);

}  // namespace unscene
