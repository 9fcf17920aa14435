#include <gtest/gtest.h>

#include "render/embree_scene.h"
#include "render/fog_of_war.h"
#include "sim/topdown.h"
#include "sim/house.h"
#include "sim/house_generator.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

TEST(TopDown, ClassMapsAndRooms) {
  const auto house = House::build(testing::two_room_plan());
  const TopDownMaps maps = build_topdown(house->scene, house->navmesh);
  EXPECT_DOUBLE_EQ(maps.grid.metres_per_cell, 0.05);
  EXPECT_EQ(maps.class_at(RoomType::bedroom, {6, 2}), kInsideTarget);
  EXPECT_EQ(maps.class_at(RoomType::bedroom, {2, 2}), kInsideOther);
  EXPECT_EQ(maps.class_at(RoomType::bedroom, {-0.3, 2}), kOutsideHouse);
  EXPECT_EQ(maps.class_at(RoomType::kitchen, {6, 2}), kInsideOther);
  const Cell centre = maps.grid.world_to_cell(Vec2(2, 2)),
             wall = maps.grid.world_to_cell(Vec2(4, 3));
  EXPECT_TRUE(maps.navigable[maps.grid.index(centre)]);
  EXPECT_FALSE(maps.navigable[maps.grid.index(wall)]);
  const auto classes = maps.class_map(RoomType::living_room);
  EXPECT_EQ(classes[maps.grid.index(centre)], kInsideTarget);
}

TEST(EgoCrop, ARoomToTheAgentsLeftIsOnTheCropsLeft) {
  const auto house = House::build(testing::two_room_plan());
  const TopDownMaps maps = build_topdown(house->scene, house->navmesh);
  const Vec2 agent(2, 2), bedroom(6, 2);
  int checked = 0;
  for (int deg = 0; deg < 360; deg += 30) {
    const Pose pose{Vec3(agent.x(), 0, agent.y()), deg * M_PI / 180};
    const Vec2 right(std::cos(pose.yaw), -std::sin(pose.yaw));
    const double side = (bedroom - agent).normalized().dot(right);
    if (std::abs(side) < 0.3) continue;
    const auto crop = ego_crop(maps, RoomType::bedroom, pose);
    int left = 0, right_count = 0;
    for (int row = 0; row < 64; ++row)
      for (int col = 0; col < 64; ++col)
        if (crop[row * 64 + col] == kInsideTarget) (col < 32 ? left : right_count)++;
    if (side < 0) {
      EXPECT_GT(left, 4 * right_count) << deg;
    } else {
      EXPECT_GT(right_count, 4 * left) << deg;
    }
    ++checked;
  }
  EXPECT_GE(checked, 8);
  // Facing -Z the bedroom (+x) is to the right; a room ahead is in the top rows.
  const auto crop = ego_crop(maps, RoomType::bedroom, Pose{Vec3(2, 0, 2), M_PI / 2});  // facing -X
  int top = 0, bottom = 0;
  for (int row = 0; row < 64; ++row)
    for (int col = 0; col < 64; ++col)
      if (crop[row * 64 + col] == kInsideTarget) (row < 32 ? top : bottom)++;
  EXPECT_GT(bottom, 4 * top);  // behind the agent
}

TEST(EgoCrop, MatchesTheAllocentricMapAtTheAgentsCell) {
  const auto house = House::build(generate_house(Split::val, 17, 0));
  const TopDownMaps maps = build_topdown(house->scene, house->navmesh);
  Rng rng(4);
  int checked = 0;
  for (int i = 0; i < 60; ++i) {
    const Pose pose{house->navmesh.random_point(rng), rng.uniform(-M_PI, M_PI)};
    if (!house->scene.room_at(pose.position, 0.6)) continue;  // well inside one room
    const auto crops = ego_crops(maps, pose);
    for (int t = 0; t < kNumTargetTypes; ++t) {
      const uint8_t expected =
          maps.class_at(static_cast<RoomType>(t), Vec2(pose.position.x(), pose.position.z()));
      for (int row : {31, 32})
        for (int col : {31, 32}) EXPECT_EQ(crops[t][row * 64 + col], expected);
    }
    ++checked;
  }
  EXPECT_GT(checked, 20);
}

TEST(FogOfWar, NeverCrossesAWallButPassesDoorways) {
  const auto house = House::build(testing::two_room_plan());
  const TopDownMaps maps = build_topdown(house->scene, house->navmesh);
  const EmbreeScene embree(house->scene);
  FogOfWar fog(embree, maps.grid);
  // Facing +X at the shared wall; the doorway (z in [0.35, 1.25]) is outside the view.
  fog.update(Pose{Vec3(2, 0, 3.5), -M_PI / 2});
  int seen_beyond = 0, seen_here = 0;
  for (int i = 0; i < maps.grid.size(); ++i) {
    if (!fog.seen()[i]) continue;
    const Vec2 p = maps.grid.cell_to_world({i / maps.grid.cols, i % maps.grid.cols});
    (p.x() > 4.1 ? seen_beyond : seen_here)++;
  }
  EXPECT_EQ(seen_beyond, 0);
  EXPECT_GT(seen_here, 200);
  // Looking through the doorway from the living room, the bedroom comes into view.
  fog.reset();
  fog.update(Pose{Vec3(2.5, 0, 0.8), -M_PI / 2});
  EXPECT_TRUE(fog.seen_at({5.0, 0.8}));
  EXPECT_FALSE(fog.seen_at({5.0, 3.5}));
  EXPECT_FALSE(fog.seen_at({1.0, 0.8}));  // behind the agent
}

}  // namespace
}  // namespace unscene
