#include <gtest/gtest.h>

#include <map>
#include <queue>
#include <set>

#include "sim/house_generator.h"
#include "sim/house_stats.h"

namespace unscene {
namespace {

constexpr int kSeeds = 200;

const std::vector<HousePlan>& plans() {
  static const std::vector<HousePlan> all = [] {
    std::vector<HousePlan> out;
    for (int i = 0; i < kSeeds; ++i) out.push_back(generate_house(Split::train, 1, i));
    return out;
  }();
  return all;
}

bool on_boundary(const Polygon& polygon, const Vec2& p) {
  return distance_to_boundary(polygon, p) < 1e-6;
}

TEST(HouseGenerator, PlansAreValidOverManySeeds) {
  for (const HousePlan& plan : plans()) {
    SCOPED_TRACE(plan.id);
    EXPECT_EQ(find_plan_problem(plan), std::nullopt);
    EXPECT_GE(plan.rooms.size(), 4u);
    EXPECT_LE(plan.rooms.size(), 14u);
    EXPECT_GE(plan.floor_area(), 40.0);
    EXPECT_LE(plan.floor_area(), 300.0);
    // Rooms tile the footprint: inside it, and together exactly as large.
    EXPECT_NEAR(plan.floor_area(), signed_area(plan.footprint), 1e-6);
    for (const Room& room : plan.rooms)
      for (const Vec2& v : room.polygon)
        EXPECT_TRUE(contains(plan.footprint, v) || on_boundary(plan.footprint, v));
  }
}

TEST(HouseGenerator, WallsAndDoorwaysSitOnSharedBoundaries) {
  for (const HousePlan& plan : plans()) {
    SCOPED_TRACE(plan.id);
    int exterior_doors = 0;
    for (const Wall& w : plan.walls) {
      EXPECT_TRUE(on_boundary(plan.rooms[w.room_a].polygon, 0.5 * (w.a + w.b)));
      if (w.exterior()) {
        EXPECT_TRUE(on_boundary(plan.footprint, 0.5 * (w.a + w.b)));
      } else {
        EXPECT_TRUE(on_boundary(plan.rooms[w.room_b].polygon, 0.5 * (w.a + w.b)));
        EXPECT_GE(w.thickness, 0.1);
        EXPECT_LE(w.thickness, 0.15);
      }
    }
    for (const Door& d : plan.doors) {
      const Wall& w = plan.walls[d.wall];
      EXPECT_FALSE(w.open);
      EXPECT_TRUE(on_boundary(plan.rooms[w.room_a].polygon, d.center));
      if (!w.exterior()) {
        EXPECT_TRUE(on_boundary(plan.rooms[w.room_b].polygon, d.center));
      }
      EXPECT_GE(d.width, 0.8 - 1e-9);
      EXPECT_LE(d.width, 1.2 + 1e-9);
      exterior_doors += w.exterior();
    }
    EXPECT_EQ(exterior_doors, 1);
    for (const Window& win : plan.windows) EXPECT_TRUE(plan.walls[win.wall].exterior());
  }
}

TEST(HouseGenerator, EveryRoomConnectsToTheEntrance) {
  for (const HousePlan& plan : plans()) {
    SCOPED_TRACE(plan.id);
    const auto links = plan.room_connections();
    int entrance = -1;
    for (const Door& d : plan.doors)
      if (plan.walls[d.wall].exterior()) entrance = plan.walls[d.wall].room_a;
    ASSERT_GE(entrance, 0);
    std::vector<bool> seen(plan.rooms.size(), false);
    std::queue<int> queue;
    queue.push(entrance);
    seen[entrance] = true;
    while (!queue.empty()) {
      const int r = queue.front();
      queue.pop();
      for (int n : links[r])
        if (!seen[n]) seen[n] = true, queue.push(n);
    }
    for (size_t r = 0; r < seen.size(); ++r) EXPECT_TRUE(seen[r]) << "room " << r;
  }
}

TEST(HouseGenerator, FurnitureStaysInsideItsRoomAndApart) {
  for (const HousePlan& plan : plans()) {
    SCOPED_TRACE(plan.id);
    for (size_t i = 0; i < plan.furniture.size(); ++i) {
      const Furniture& f = plan.furniture[i];
      const Rect fp = f.footprint();
      for (const Vec2& corner :
           {fp.min, fp.max, Vec2(fp.min.x(), fp.max.y()), Vec2(fp.max.x(), fp.min.y())})
        EXPECT_TRUE(contains_with_margin(plan.rooms[f.room].polygon, corner, 0.05)) << f.kind;
      for (size_t k = i + 1; k < plan.furniture.size(); ++k)
        EXPECT_FALSE(fp.overlaps(plan.furniture[k].footprint()))
            << f.kind << " / " << plan.furniture[k].kind;
    }
  }
}

TEST(HouseGenerator, VarietyMatchesTheBrief) {
  const HouseStats stats = compute_house_stats(plans());
  EXPECT_EQ(stats.shapes.size(), 4u);  // rectangle, L, T, U
  int multi_bed = 0, multi_bath = 0, no_dining = 0, open_plan = 0, with_hallway = 0;
  for (const HousePlan& plan : plans()) {
    std::map<RoomType, int> count;
    for (const Room& r : plan.rooms) ++count[r.type];
    multi_bed += count[RoomType::bedroom] > 1;
    multi_bath += count[RoomType::bathroom] > 1;
    no_dining += count[RoomType::dining_room] == 0;
    with_hallway += count[RoomType::hallway] > 0;
    open_plan +=
        std::any_of(plan.walls.begin(), plan.walls.end(), [](const Wall& w) { return w.open; });
    EXPECT_GE(count[RoomType::kitchen], 1);
    EXPECT_GE(count[RoomType::bathroom], 1);
  }
  EXPECT_GT(multi_bed, kSeeds / 3);
  EXPECT_GT(multi_bath, kSeeds / 5);
  EXPECT_GT(no_dining, kSeeds / 10);
  EXPECT_GT(open_plan, kSeeds / 10);
  EXPECT_GT(with_hallway, kSeeds / 3);
  // Kitchens sit next to dining rooms in most houses that have both.
  const auto& pairs = stats.connections;
  const auto kd = pairs.find({RoomType::dining_room, RoomType::kitchen});
  ASSERT_NE(kd, pairs.end());
  EXPECT_GT(kd->second, stats.types.at(RoomType::dining_room).houses_with / 2);
}

TEST(HouseGenerator, MaterialsFollowRoomTypeWithoutDecidingIt) {
  std::map<RoomType, std::map<std::string, int>> floors;
  for (const HousePlan& plan : plans())
    for (const Room& r : plan.rooms) ++floors[r.type][r.floor.kind];
  auto share = [&](RoomType t, const std::string& kind) {
    int total = 0;
    for (const auto& [k, n] : floors[t]) total += n;
    return static_cast<double>(floors[t][kind]) / total;
  };
  EXPECT_GT(share(RoomType::bathroom, "tile"), share(RoomType::bedroom, "tile") + 0.4);
  EXPECT_GT(share(RoomType::bedroom, "carpet"), 0.2);
  EXPECT_LT(share(RoomType::bathroom, "tile"), 1.0);
  EXPECT_GT(floors[RoomType::bedroom].size(), 1u);
}

}  // namespace
}  // namespace unscene
