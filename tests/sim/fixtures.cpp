#include "tests/sim/fixtures.h"

namespace unscene::testing {

HousePlan two_room_plan() {
  HousePlan plan;
  plan.id = "fixture-two-rooms";
  plan.split = Split::val;
  plan.seed = 1;
  plan.shape = "rectangle";
  plan.wall_height = 2.6;
  plan.footprint = {{0, 0}, {8, 0}, {8, 4}, {0, 4}};
  const Material paint{"paint", Vec3(0.9, 0.9, 0.9)};
  const Material wood{"wood", Vec3(0.6, 0.4, 0.3)};
  plan.rooms.push_back({RoomType::living_room, {{0, 0}, {4, 0}, {4, 4}, {0, 4}}, wood, paint});
  plan.rooms.push_back({RoomType::bedroom, {{4, 0}, {8, 0}, {8, 4}, {4, 4}}, wood, paint});
  auto wall = [&](Vec2 a, Vec2 b, int ra, int rb) {
    Wall w;
    w.a = a, w.b = b, w.room_a = ra, w.room_b = rb;
    w.thickness = rb == kOutside ? 0.2 : 0.12;
    plan.walls.push_back(w);
  };
  wall({0, 0}, {4, 0}, 0, kOutside);
  wall({4, 0}, {8, 0}, 1, kOutside);
  wall({0, 4}, {4, 4}, 0, kOutside);
  wall({4, 4}, {8, 4}, 1, kOutside);
  wall({0, 0}, {0, 4}, 0, kOutside);
  wall({8, 0}, {8, 4}, 1, kOutside);
  wall({4, 0}, {4, 4}, 0, 1);
  plan.doors.push_back({6, {4, 0.8}, 0.9, 2.1});
  plan.doors.push_back({4, {0, 2}, 1.0, 2.1});
  return plan;
}

}  // namespace unscene::testing
