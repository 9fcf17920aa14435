#include <gtest/gtest.h>

#include "sim/house_generator.h"
#include "sim/navmesh.h"
#include "sim/scene.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

// A navigable point well inside `room`, found on a 0.25 m lattice.
std::optional<Vec3> point_in_room(const Scene& scene, const NavMesh& navmesh, int room) {
  const Polygon& polygon = scene.plan.rooms[room].polygon;
  const Rect box = bounding_rect(polygon);
  for (double x = box.min.x() + 0.125; x < box.max.x(); x += 0.25)
    for (double z = box.min.y() + 0.125; z < box.max.y(); z += 0.25) {
      const Vec3 p(x, 0, z);
      if (contains_with_margin(polygon, {x, z}, 0.3) && navmesh.is_navigable(p))
        return navmesh.snap(p);
    }
  return std::nullopt;
}

TEST(NavMesh, EveryHouseIsOneIslandWithEveryRoomReachable) {
  for (int i = 0; i < 200; ++i) {
    const Scene scene = build_scene(generate_house(Split::val, 2, i));
    SCOPED_TRACE(scene.plan.id);
    const NavMesh navmesh = NavMesh::build(scene);
    EXPECT_EQ(navmesh.island_count(), 1);
    const auto origin = point_in_room(scene, navmesh, 0);
    ASSERT_TRUE(origin.has_value());
    for (size_t r = 1; r < scene.plan.rooms.size(); ++r) {
      const auto p = point_in_room(scene, navmesh, static_cast<int>(r));
      ASSERT_TRUE(p.has_value()) << "room " << r << " " << name_of(scene.plan.rooms[r].type);
      EXPECT_LT(navmesh.geodesic_distance(*origin, *p), kUnreachable) << "room " << r;
    }
  }
}

class FixtureNavMesh : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(build_scene(testing::two_room_plan()));
    navmesh_ = new NavMesh(NavMesh::build(*scene_));
  }
  static void TearDownTestSuite() {
    delete navmesh_;
    delete scene_;
  }
  static Scene* scene_;
  static NavMesh* navmesh_;
};
Scene* FixtureNavMesh::scene_ = nullptr;
NavMesh* FixtureNavMesh::navmesh_ = nullptr;

TEST_F(FixtureNavMesh, GeodesicEqualsEuclideanAcrossAnOpenRoom) {
  const Vec3 a(1, 0, 1), b(3, 0, 3.2);
  const double geodesic = navmesh_->geodesic_distance(a, b);
  EXPECT_NEAR(geodesic, (a - b).norm(), 0.01 * (a - b).norm());
}

TEST_F(FixtureNavMesh, GeodesicDetoursThroughTheDoorway) {
  // Both points near the far (z = 4) wall; the doorway spans z in [0.35, 1.25].
  const Vec3 a(2, 0, 3.5), b(6, 0, 3.5);
  const double geodesic = navmesh_->geodesic_distance(a, b);
  const Vec3 corner(4, 0, 1.25 - 0.1);  // upper jamb, less the agent radius
  const double via_door = (a - corner).norm() + (corner - b).norm();
  EXPECT_GT(geodesic, 1.4 * (a - b).norm());
  EXPECT_NEAR(geodesic, via_door, 0.15);
  const ShortestPath path = navmesh_->shortest_path(a, b);
  ASSERT_GE(path.points.size(), 3u);
  EXPECT_NEAR(path.points.front().x(), 2, 1e-3);
  EXPECT_NEAR(path.points.back().x(), 6, 1e-3);
}

TEST_F(FixtureNavMesh, StepIntoAWallSlidesAlongIt) {
  // Near the z = 0 wall (inner face at 0.1, plus the agent radius), heading into it at 45 deg.
  const Vec3 from(1, 0, 0.3), to(1.2, 0, 0.1);
  const StepResult step = navmesh_->try_step(from, to);
  EXPECT_TRUE(step.collided);
  EXPECT_GT(step.position.x(), 1.15);
  EXPECT_GE(step.position.z(), 0.18);
  const StepResult free_step = navmesh_->try_step(Vec3(2, 0, 2), Vec3(2, 0, 1.75));
  EXPECT_FALSE(free_step.collided);
  EXPECT_NEAR(free_step.position.x(), 2, 1e-4);
  EXPECT_NEAR(free_step.position.z(), 1.75, 1e-4);
  EXPECT_NEAR(free_step.position.y(), 0, 0.02);  // the navmesh floats 1 cm above the floor
}

TEST_F(FixtureNavMesh, SnapsAndRefusesPointsOffTheMesh) {
  EXPECT_TRUE(navmesh_->is_navigable(Vec3(2, 0, 2)));
  EXPECT_FALSE(navmesh_->is_navigable(Vec3(4, 0, 3)));  // inside the shared wall
  EXPECT_FALSE(navmesh_->snap(Vec3(30, 0, 30)).has_value());
  EXPECT_EQ(navmesh_->island_count(), 1);
  EXPECT_GT(navmesh_->island_radius(0), 3.0);
  EXPECT_EQ(navmesh_->geodesic_distance(Vec3(2, 0, 2), Vec3(30, 0, 30)), kUnreachable);
  const double clearance = navmesh_->distance_to_obstacle(Vec3(2, 0, 2));
  EXPECT_GT(clearance, 1.7);
  EXPECT_LT(clearance, 1.95);
}

TEST(NavMesh, GeodesicIsSymmetricAndNeverShorterThanEuclidean) {
  const Scene scene = build_scene(generate_house(Split::val, 9, 4));
  const NavMesh navmesh = NavMesh::build(scene);
  Rng rng(5);
  for (int i = 0; i < 300; ++i) {
    const Vec3 a = navmesh.random_point(rng), b = navmesh.random_point(rng);
    ASSERT_TRUE(navmesh.is_navigable(a));
    const double ab = navmesh.geodesic_distance(a, b), ba = navmesh.geodesic_distance(b, a);
    ASSERT_LT(ab, kUnreachable);
    EXPECT_GE(ab, (a - b).norm() - 1e-4);
    EXPECT_NEAR(ab, ba, 1e-3 + 0.01 * ab);
  }
}

TEST(NavMesh, RandomPointsAreSeeded) {
  const Scene scene = build_scene(generate_house(Split::val, 9, 5));
  const NavMesh navmesh = NavMesh::build(scene);
  Rng a(8), b(8);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(navmesh.random_point(a), navmesh.random_point(b));
}

}  // namespace
}  // namespace unscene
