#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <Eigen/Geometry>

#include <filesystem>

#include "sim/house_generator.h"
#include "sim/io.h"
#include "sim/scene.h"
#include "sim/scene_glb.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

double floor_triangle_area(const Scene& scene) {
  double area = 0;
  const Mesh& m = scene.mesh;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    if (scene.surface_of_triangle(t) != Surface::floor) continue;
    const Eigen::Vector3f a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                          c = m.positions[m.indices[3 * t + 2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    EXPECT_GT(n.y(), 0) << "floors face up";
    area += 0.5 * n.norm();
  }
  return area;
}

TEST(Scene, MeshCarriesMaterialAndRoomPerTriangle) {
  const HousePlan plan = generate_house(Split::val, 3, 1);
  const Scene scene = build_scene(plan);
  const Mesh& m = scene.mesh;
  ASSERT_GT(m.triangle_count(), 100u);
  EXPECT_EQ(m.triangle_material.size(), m.triangle_count());
  EXPECT_EQ(m.triangle_room.size(), m.triangle_count());
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    EXPECT_LT(m.triangle_material[t], static_cast<int>(scene.materials.size()));
    EXPECT_GE(m.triangle_room[t], kOutside);
    EXPECT_LT(m.triangle_room[t], static_cast<int>(plan.rooms.size()));
  }
  EXPECT_NEAR(floor_triangle_area(scene), plan.floor_area(), 1e-3);
  std::set<Surface> surfaces;
  for (const SceneMaterial& sm : scene.materials) surfaces.insert(sm.surface);
  EXPECT_EQ(surfaces.size(), 5u);
}

TEST(Scene, RoomQueriesHonourTheMargin) {
  const Scene scene = build_scene(testing::two_room_plan());
  EXPECT_EQ(scene.room_at(Vec3(1, 0, 1)), 0);
  EXPECT_EQ(scene.room_at(Vec3(6, 0, 1)), 1);
  EXPECT_EQ(scene.room_at(Vec3(9, 0, 1)), std::nullopt);
  EXPECT_TRUE(scene.in_room_of_type(Vec3(4.25, 0, 2), RoomType::bedroom, 0.2));
  EXPECT_FALSE(scene.in_room_of_type(Vec3(4.15, 0, 2), RoomType::bedroom, 0.2));
  EXPECT_FALSE(scene.in_room_of_type(Vec3(2, 0, 2), RoomType::bedroom, 0.2));
}

TEST(Scene, DoorwaysAreGapsInTheWall) {
  // No wall triangle may cross the doorway's opening below the lintel.
  const Scene scene = build_scene(testing::two_room_plan());
  const Mesh& m = scene.mesh;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    if (scene.surface_of_triangle(t) != Surface::wall) continue;
    Eigen::Vector3f lo = m.positions[m.indices[3 * t]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(m.positions[m.indices[3 * t + k]]);
      hi = hi.cwiseMax(m.positions[m.indices[3 * t + k]]);
    }
    const bool in_shared_wall = lo.x() > 3.9f && hi.x() < 4.1f;
    const bool spans_opening = lo.z() < 0.8f && hi.z() > 0.8f && lo.y() < 1.0f;
    EXPECT_FALSE(in_shared_wall && spans_opening);
  }
}

TEST(Scene, GlbIsWrittenAndReadsBack) {
  const Scene scene = build_scene(generate_house(Split::val, 3, 2));
  const std::filesystem::path dir = std::filesystem::path(UNSCENE_TEST_TMP) / "glb";
  make_directories(dir);
  const auto path = dir / "house.glb";
  write_glb(scene, path);
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << err;
  ASSERT_EQ(model.meshes.size(), 1u);
  size_t indices = 0;
  for (const auto& primitive : model.meshes[0].primitives)
    indices += model.accessors[primitive.indices].count;
  EXPECT_EQ(indices, scene.mesh.indices.size());
  EXPECT_EQ(model.accessors[model.meshes[0].primitives[0].attributes.at("POSITION")].count,
            scene.mesh.positions.size());
}

}  // namespace
}  // namespace unscene
