#include "tests/sim/fixtures.h"

namespace unscene::testing {

namespace {

struct RowRoom {
  RoomType type;
  double width;
};

// Rooms side by side along x, 4 m deep (z in [0, 4]), wood floors and white paint; a
// doorway in each shared wall centred at z = shared_door_z[i], and one exterior door on the
// wall `exterior_wall` (an index into the walls as built here) centred at `exterior_at`.
HousePlan rooms_in_a_row(const std::string& id, const std::vector<RowRoom>& rooms,
                         const std::vector<double>& shared_door_z, double shared_door_width,
                         int exterior_wall, const Vec2& exterior_at) {
  HousePlan plan;
  plan.id = id;
  plan.split = Split::val;
  plan.seed = 1;
  plan.shape = "rectangle";
  plan.wall_height = 2.6;
  const Material paint{"paint", Vec3(0.9, 0.9, 0.9)};
  const Material wood{"wood", Vec3(0.6, 0.4, 0.3)};
  std::vector<double> x = {0};
  for (const RowRoom& r : rooms) x.push_back(x.back() + r.width);
  plan.footprint = {{0, 0}, {x.back(), 0}, {x.back(), 4}, {0, 4}};
  for (size_t i = 0; i < rooms.size(); ++i)
    plan.rooms.push_back(
        {rooms[i].type, {{x[i], 0}, {x[i + 1], 0}, {x[i + 1], 4}, {x[i], 4}}, wood, paint});
  auto wall = [&](Vec2 a, Vec2 b, int ra, int rb) {
    Wall w;
    w.a = a, w.b = b, w.room_a = ra, w.room_b = rb;
    w.thickness = rb == kOutside ? 0.2 : 0.12;
    plan.walls.push_back(w);
  };
  const int n = static_cast<int>(rooms.size());
  for (int i = 0; i < n; ++i) wall({x[i], 0}, {x[i + 1], 0}, i, kOutside);
  for (int i = 0; i < n; ++i) wall({x[i], 4}, {x[i + 1], 4}, i, kOutside);
  wall({0, 0}, {0, 4}, 0, kOutside);
  wall({x.back(), 0}, {x.back(), 4}, n - 1, kOutside);
  for (int i = 1; i < n; ++i) {
    wall({x[i], 0}, {x[i], 4}, i - 1, i);
    plan.doors.push_back({static_cast<int>(plan.walls.size()) - 1,
                          {x[i], shared_door_z[i - 1]},
                          shared_door_width,
                          2.1});
  }
  plan.doors.push_back({exterior_wall, exterior_at, 1.0, 2.1});
  return plan;
}

}  // namespace

HousePlan two_room_plan() {
  // Walls: 0-1 bottom, 2-3 top, 4 left, 5 right, 6 shared; doors[0] is the shared doorway.
  return rooms_in_a_row("fixture-two-rooms", {{RoomType::living_room, 4}, {RoomType::bedroom, 4}},
                        {0.8}, 0.9, 4, {0, 2});
}

}  // namespace unscene::testing

#include <unistd.h>

#include <filesystem>

#include "sim/error.h"
#include "sim/io.h"

namespace unscene::testing {

HousePlan three_room_plan() {
  // Walls: 0-2 bottom, 3-5 top, 6 left, 7 right, 8-9 shared; the exterior door on the bottom.
  HousePlan plan =
      rooms_in_a_row("fixture-three-rooms",
                     {{RoomType::bedroom, 4}, {RoomType::living_room, 12}, {RoomType::bedroom, 4}},
                     {2, 2}, 0.9, 1, {10, 0});
  plan.seed = 2;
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

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace unscene::testing
