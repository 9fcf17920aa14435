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

#include <unistd.h>

#include <filesystem>

#include "sim/io.h"

namespace unscene::testing {

HousePlan three_room_plan() {
  HousePlan plan;
  plan.id = "fixture-three-rooms";
  plan.split = Split::val;
  plan.seed = 2;
  plan.shape = "rectangle";
  plan.wall_height = 2.6;
  plan.footprint = {{0, 0}, {20, 0}, {20, 4}, {0, 4}};
  const Material paint{"paint", Vec3(0.9, 0.9, 0.9)};
  const Material wood{"wood", Vec3(0.6, 0.4, 0.3)};
  plan.rooms.push_back({RoomType::bedroom, {{0, 0}, {4, 0}, {4, 4}, {0, 4}}, wood, paint});
  plan.rooms.push_back({RoomType::living_room, {{4, 0}, {16, 0}, {16, 4}, {4, 4}}, wood, paint});
  plan.rooms.push_back({RoomType::bedroom, {{16, 0}, {20, 0}, {20, 4}, {16, 4}}, wood, paint});
  auto wall = [&](Vec2 a, Vec2 b, int ra, int rb) {
    Wall w;
    w.a = a, w.b = b, w.room_a = ra, w.room_b = rb;
    w.thickness = rb == kOutside ? 0.2 : 0.12;
    plan.walls.push_back(w);
  };
  wall({0, 0}, {4, 0}, 0, kOutside);
  wall({4, 0}, {16, 0}, 1, kOutside);
  wall({16, 0}, {20, 0}, 2, kOutside);
  wall({0, 4}, {4, 4}, 0, kOutside);
  wall({4, 4}, {16, 4}, 1, kOutside);
  wall({16, 4}, {20, 4}, 2, kOutside);
  wall({0, 0}, {0, 4}, 0, kOutside);
  wall({20, 0}, {20, 4}, 2, kOutside);
  wall({4, 0}, {4, 4}, 0, 1);
  wall({16, 0}, {16, 4}, 1, 2);
  plan.doors.push_back({8, {4, 2}, 0.9, 2.1});
  plan.doors.push_back({9, {16, 2}, 0.9, 2.1});
  plan.doors.push_back({1, {10, 0}, 1.0, 2.1});
  return plan;
}

std::string scratch_dir(const std::string& name) {
  // Per process: ctest runs test cases of one suite in parallel processes.
  const std::filesystem::path dir =
      std::filesystem::path(UNSCENE_TEST_TMP) / std::to_string(::getpid()) / name;
  std::filesystem::remove_all(dir);
  make_directories(dir);
  return dir.string();
}

std::string write_plans(const std::string& name, const std::vector<HousePlan>& plans) {
  const std::filesystem::path dir = scratch_dir("plans-" + name);
  for (const HousePlan& plan : plans) save_house_plan(plan, dir / (plan.id + ".house.json"));
  return dir.string();
}

}  // namespace unscene::testing
