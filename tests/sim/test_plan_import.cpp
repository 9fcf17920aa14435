// The floor-plan importer (sim/plan_import.h) on the twelve real Raster-to-Vector plans of
// tests/data/real-plans and on a small plan drawn here.
#include <gtest/gtest.h>

#include <filesystem>

#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "sim/plan_import.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// Two 3 x 4 m rooms side by side at 40 px/m, a door between them, the walls' ends a few
// pixels short of each other and past each other, as real annotations are.
const char* kTwoRooms =
    "0\t0\t240\t0\twall\t1\t1\n"
    "243\t0\t243\t160\twall\t1\t1\n"   // 3 px past the top wall's end
    "240\t163\t0\t163\twall\t1\t1\n"   // 3 px below the corner
    "0\t160\t0\t3\twall\t1\t1\n"       // 3 px short of the top
    "120\t0\t120\t160\twall\t1\t1\n"
    "120\t60\t120\t94\tdoor\t1\t1\n"
    "40\t60\t60\t80\tbedroom\t1\t1\n"
    "170\t60\t190\t80\tkitchen\t1\t1\n"
    "20\t20\t30\t30\ttoilet\t1\t1\n";  // an icon, not a room

TEST(PlanImport, ASmallPlanWithGapsAndOvershootsBecomesTwoRoomsAndTheirDoor) {
  PlanImportSettings settings;
  settings.pixels_per_metre = 40;
  PlanImportReport report;
  const HousePlan plan =
      import_r2v_plan(kTwoRooms, "two.txt", "two", Split::test, 1, settings, &report);
  ASSERT_EQ(plan.rooms.size(), 2u);
  EXPECT_EQ(plan.rooms[0].type, RoomType::bedroom);
  EXPECT_EQ(plan.rooms[1].type, RoomType::kitchen);
  // The walls' centre lines enclose 3 x 4.075 and 3.075 x 4.075 m (the right and bottom walls
  // run 3 px out); the rooms end on them within a cell of the 5 cm grid.
  EXPECT_NEAR(signed_area(plan.rooms[0].polygon), 3.0 * 4.075, 0.45);
  EXPECT_NEAR(signed_area(plan.rooms[1].polygon), 3.075 * 4.075, 0.45);
  EXPECT_NEAR(plan.floor_area(), 6.075 * 4.075, 0.7);
  ASSERT_EQ(plan.doors.size(), 1u);
  EXPECT_FALSE(plan.walls[plan.doors[0].wall].exterior());
  EXPECT_NEAR(plan.doors[0].width, 34 / 40.0, 0.01);
  EXPECT_NEAR(plan.doors[0].center.x(), 3.0, 0.06);
  EXPECT_NEAR(plan.doors[0].center.y(), 77 / 40.0, 0.06);
  EXPECT_EQ(report.doors_added, 0);
  EXPECT_FALSE(find_plan_problem(plan));
  EXPECT_FALSE(walkability_problem(*House::build(plan)));
}

TEST(PlanImport, TheScaleComesFromTheDoorsWhenNotGiven) {
  PlanImportReport report;
  import_r2v_plan(kTwoRooms, "two.txt", "two", Split::test, 1, {}, &report);
  EXPECT_NEAR(report.pixels_per_metre, 34 / 0.85, 1e-9);  // the only door is 0.85 m
}

TEST(PlanImport, EveryRealPlanImportsAsOneWalkableHouseOrIsRefusedWithItsReason) {
  const fs::path dir = fs::path(UNSCENE_TEST_DATA) / "real-plans";
  int imported = 0, files = 0;
  for (int i = 1; i <= 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "r2v-%02d.txt", i);
    const fs::path path = dir / name;
    ++files;
    SCOPED_TRACE(name);
    try {
      PlanImportReport report;
      const HousePlan plan = import_r2v_plan(read_file(path), path.string(), name, Split::test,
                                             static_cast<uint64_t>(i), {}, &report);
      const auto house = House::build(plan);
      EXPECT_FALSE(walkability_problem(*house)) << *walkability_problem(*house);
      EXPECT_GE(plan.rooms.size(), 3u);
      EXPECT_GT(plan.floor_area(), 15.0);
      EXPECT_LT(plan.floor_area(), 200.0);
      bool has_target = false;
      for (const Room& room : plan.rooms) has_target |= is_target(room.type);
      EXPECT_TRUE(has_target);
      ++imported;
    } catch (const Error& e) {
      // A refusal names the file and says why, in one line.
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path.string() + ": cannot be made into a house: ", 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
  EXPECT_EQ(files, 12);
  EXPECT_GE(imported, 11);  // r2v-10's smallest closet is a sliver: refused
}

TEST(PlanImport, MalformedLinesAndPlansWithoutRoomsAreOneLineErrors) {
  try {
    import_r2v_plan("0\t0\t10\twall\n", "bad.txt", "bad", Split::test, 1);
    FAIL() << "a line of four fields imported";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("bad.txt:1: ", 0), 0u) << e.what();
  }
  try {
    import_r2v_plan("0\t0\t100\t0\twall\t1\t1\n0\t0\t0\t100\tdoor\t1\t1\n", "empty.txt", "e",
                    Split::test, 1);
    FAIL() << "a plan without rooms imported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("empty.txt: cannot be made into a house: "),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace unscene
