#include <gtest/gtest.h>

#include "sim/motion.h"
#include "sim/navmesh.h"
#include "sim/scene.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

TEST(Motion, HabitatActionSemantics) {
  const Scene scene = build_scene(testing::two_room_plan());
  const NavMesh navmesh = NavMesh::build(scene);
  Pose pose{Vec3(2, 0, 2), 0};
  const MotionResult forward = apply_action(navmesh, pose, Action::move_forward);
  EXPECT_NEAR(forward.pose.position.z(), 1.75, 1e-4);  // yaw 0 faces -Z
  EXPECT_NEAR(forward.pose.position.x(), 2, 1e-4);
  EXPECT_FALSE(forward.collided);
  const MotionResult left = apply_action(navmesh, pose, Action::turn_left);
  EXPECT_NEAR(left.pose.yaw, 10 * M_PI / 180, 1e-12);
  EXPECT_EQ(left.pose.position, pose.position);
  // Facing -X after a left turn of 90 degrees.
  pose.yaw = M_PI / 2;
  EXPECT_NEAR(apply_action(navmesh, pose, Action::move_forward).pose.position.x(), 1.75, 1e-4);
  EXPECT_EQ(apply_action(navmesh, pose, Action::stop).pose.position, pose.position);
}

TEST(Motion, WalkingIntoAWallCollides) {
  const Scene scene = build_scene(testing::two_room_plan());
  const NavMesh navmesh = NavMesh::build(scene);
  Pose pose{Vec3(2, 0, 3.0), M_PI};  // facing +Z, towards the z = 4 wall
  int collisions = 0;
  for (int i = 0; i < 8; ++i) {
    const MotionResult r = apply_action(navmesh, pose, Action::move_forward);
    collisions += r.collided;
    pose = r.pose;
  }
  EXPECT_GE(collisions, 4);
  EXPECT_LT(pose.position.z(), 3.85);
}

TEST(Motion, QuaternionsFollowHabitatsLayout) {
  for (double yaw : {0.0, 0.3, -2.0, 3.1}) {
    const auto q = yaw_to_quaternion(yaw);
    EXPECT_EQ(q[0], 0);
    EXPECT_EQ(q[2], 0);
    EXPECT_NEAR(*quaternion_to_yaw(q), yaw, 1e-12);
  }
  EXPECT_FALSE(quaternion_to_yaw({0, 0.5, 0, 0.5}).has_value());        // not unit
  EXPECT_FALSE(quaternion_to_yaw({0.7071, 0, 0, 0.7071}).has_value());  // not about +Y
  EXPECT_NEAR(wrap_angle(3 * M_PI), M_PI, 1e-12);
}

}  // namespace
}  // namespace unscene
