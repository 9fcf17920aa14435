// The 3D scene built from a house plan: one triangle mesh (floors, ceilings, walls with
// their door and window openings, furniture) with a material and a room id per triangle,
// and the room regions for point-in-room queries. Built deterministically; immutable.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "sim/house_plan.h"

namespace unscene {

// ground: the terrain outside the house, seen through windows and the front door.
enum class Surface { floor, ceiling, wall, furniture, ground };

struct SceneMaterial {
  Material material;
  Surface surface;
};

// Flat-shaded: vertices are not shared between faces, so normals and texture coordinates
// (planar, in metres) are per face.
struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector2f> uvs;
  std::vector<uint32_t> indices;       // three per triangle, counter-clockwise seen from the front
  std::vector<int> triangle_material;  // index into Scene::materials
  std::vector<int> triangle_room;      // room the face looks into, or kOutside

  size_t triangle_count() const { return indices.size() / 3; }
};

class Scene {
 public:
  HousePlan plan;
  Mesh mesh;
  std::vector<SceneMaterial> materials;

  Surface surface_of_triangle(size_t triangle) const {
    return materials[mesh.triangle_material[triangle]].surface;
  }

  // The room containing the floor point (x, z) at least `margin` metres inside its
  // boundary, or nullopt.
  std::optional<int> room_at(const Vec2& xz, double margin = 0) const;
  std::optional<int> room_at(const Vec3& p, double margin = 0) const {
    return room_at(Vec2(p.x(), p.z()), margin);
  }
  // Inside some room of `type` by at least `margin`.
  bool in_room_of_type(const Vec3& p, RoomType type, double margin) const;
};

Scene build_scene(const HousePlan& plan);

}  // namespace unscene
