#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "sim/error.h"
#include "sim/house_generator.h"
#include "sim/house_plan.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

std::string error_of(const std::string& text, const std::string& source = "plan.house.json") {
  try {
    parse_house_plan(text, source);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(HousePlan, JsonRoundTripIsExact) {
  const HousePlan plan = generate_house(Split::val, 7, 3);
  const std::string text = to_json_text(plan);
  const HousePlan back = parse_house_plan(text, "memory");
  EXPECT_EQ(to_json_text(back), text);
  EXPECT_EQ(back.id, plan.id);
  EXPECT_EQ(back.seed, plan.seed);
  EXPECT_EQ(back.rooms.size(), plan.rooms.size());
}

TEST(HousePlan, SameSplitAndSeedGiveIdenticalBytes) {
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(to_json_text(generate_house(Split::train, 11, i)),
              to_json_text(generate_house(Split::train, 11, i)));
  EXPECT_NE(to_json_text(generate_house(Split::train, 11, 0)),
            to_json_text(generate_house(Split::train, 12, 0)));
}

TEST(HousePlan, SplitsUseDisjointSeedStreams) {
  std::set<uint64_t> train;
  for (int s = 0; s < 20; ++s)
    for (int i = 0; i < 50; ++i) train.insert(house_seed(Split::train, s, i));
  for (Split split : {Split::val, Split::test})
    for (int s = 0; s < 20; ++s)
      for (int i = 0; i < 50; ++i) {
        const uint64_t seed = house_seed(split, s, i);
        EXPECT_EQ(train.count(seed), 0u);
        EXPECT_EQ(seed >> 62, static_cast<uint64_t>(split));
      }
  EXPECT_EQ(generate_house(Split::test, 5, 2).split, Split::test);
}

TEST(HousePlan, RefusesBadInputWithOneLineNamingTheProblem) {
  const std::string good = to_json_text(testing::two_room_plan());
  EXPECT_TRUE(error_of(good).empty());

  const std::string truncated = error_of(good.substr(0, good.size() / 2));
  EXPECT_NE(truncated.find("plan.house.json"), std::string::npos);
  EXPECT_NE(truncated.find("truncated"), std::string::npos);
  EXPECT_NE(error_of("hello").find("not valid JSON"), std::string::npos);

  std::string wrong_version = good;
  wrong_version.replace(wrong_version.find("\"version\": 1"), 12, "\"version\": 9");
  EXPECT_NE(error_of(wrong_version).find("unsupported plan version 9"), std::string::npos);

  std::string missing = good;
  missing.replace(missing.find("\"wall_height\""), 13, "\"wall_heighX\"");
  EXPECT_NE(error_of(missing).find("missing field 'wall_height'"), std::string::npos);

  HousePlan overlap = testing::two_room_plan();
  overlap.rooms[1].polygon = {{3, 0}, {8, 0}, {8, 4}, {3, 4}};
  EXPECT_NE(error_of(to_json_text(overlap)).find("overlap"), std::string::npos);

  HousePlan closed = testing::two_room_plan();
  closed.doors.erase(closed.doors.begin());
  EXPECT_NE(error_of(to_json_text(closed)).find("room 1 (bedroom) has no doorway"),
            std::string::npos);

  HousePlan off_wall = testing::two_room_plan();
  off_wall.doors[0].center = {5, 0.8};
  EXPECT_NE(error_of(to_json_text(off_wall)).find("doors[0] is not on its wall"),
            std::string::npos);

  for (const std::string& message : {truncated, error_of(wrong_version), error_of(missing)})
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

// The two-room fixture with a piece of furniture, for the range checks.
HousePlan furnished_plan() {
  HousePlan plan = testing::two_room_plan();
  Furniture bed;
  bed.kind = "bed";
  bed.room = 1;
  bed.center = {6, 2};
  bed.size = {1.4, 0.55, 2.0};
  bed.material = {"fabric", Vec3(0.5, 0.4, 0.3)};
  plan.furniture.push_back(bed);
  return plan;
}

bool refused(const HousePlan& plan, const std::string& words) {
  const std::string message = error_of(to_json_text(plan));
  EXPECT_NE(message.find(words), std::string::npos) << "got: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message.find(words) != std::string::npos;
}

// Issue 15: sizes and centres of 1e9 crashed Recast (NavMesh::build), a footprint point of
// 1e300 crashed the snapshot; now the plan is refused, naming the element.
TEST(HousePlan, RefusesCoordinatesAndSizesOutOfRange) {
  EXPECT_TRUE(error_of(to_json_text(furnished_plan())).empty());
  HousePlan huge = furnished_plan();
  huge.furniture[0].size = {1e9, 1e9, 1e9};
  EXPECT_TRUE(refused(huge, "furniture[0].size must be positive, at most 100 m"));
  HousePlan far = furnished_plan();
  far.furniture[0].center = {1e9, 1e9};
  EXPECT_TRUE(refused(far, "furniture[0].center [1e+09, 1e+09] is off the footprint"));
  HousePlan tall = furnished_plan();
  tall.furniture[0].size.y() = 3;  // above the 2.6 m ceiling
  EXPECT_TRUE(refused(tall, "furniture[0].size"));
  HousePlan flat = furnished_plan();
  flat.furniture[0].size.x() = 0;
  EXPECT_TRUE(refused(flat, "furniture[0].size must be positive"));
  HousePlan turned = furnished_plan();
  turned.furniture[0].facing_deg = 45;
  EXPECT_TRUE(refused(turned, "furniture[0].facing_deg must be 0, 90, 180 or 270, not 45"));
  HousePlan outline = furnished_plan();
  outline.footprint[2] = {1e300, 4};
  EXPECT_TRUE(refused(outline, "footprint[2] = [1e+300, 4] is out of range"));
  HousePlan wide = furnished_plan();
  wide.footprint[1].x() = wide.footprint[2].x() = 500;
  EXPECT_TRUE(refused(wide, "the footprint spans 500 m, more than 100 m"));
  HousePlan wall = furnished_plan();
  wall.walls[0].b = {40, 0};
  EXPECT_TRUE(refused(wall, "walls[0] reaches [40, 0], off the footprint"));
}

TEST(HousePlan, RefusesColoursOutsideTheUnitRangeAndUnknownMaterials) {
  HousePlan bright = furnished_plan();
  bright.furniture[0].material.color = {1.5, 0.2, 0.2};
  EXPECT_TRUE(refused(bright, "furniture[0].material.color must be linear RGB in [0, 1]"));
  HousePlan dark = furnished_plan();
  dark.rooms[0].floor.color = {-0.1, 0.2, 0.2};
  EXPECT_TRUE(refused(dark, "rooms[0].floor.color must be linear RGB in [0, 1]"));
  HousePlan unknown = furnished_plan();
  unknown.rooms[1].wall.kind = "marble";
  EXPECT_TRUE(refused(unknown, "rooms[1].wall.kind 'marble' is not a known material"));
}

// Houses may sit anywhere near the origin: negative coordinates are fine within 10 km.
TEST(HousePlan, AcceptsAHouseAwayFromTheOriginAndRefusesOneTooFar) {
  auto shifted = [](double dx, double dz) {
    HousePlan plan = furnished_plan();
    const Vec2 d(dx, dz);
    for (Vec2& p : plan.footprint) p += d;
    for (Room& r : plan.rooms)
      for (Vec2& p : r.polygon) p += d;
    for (Wall& w : plan.walls) w.a += d, w.b += d;
    for (Door& door : plan.doors) door.center += d;
    for (Furniture& f : plan.furniture) f.center += d;
    return plan;
  };
  EXPECT_TRUE(error_of(to_json_text(shifted(-5000, -9000))).empty());
  EXPECT_TRUE(refused(shifted(-20000, 0), "footprint[0] = [-20000, 0] is out of range"));
}

// Issue 15: self-intersecting rooms were accepted by every command.
TEST(HousePlan, RefusesSelfIntersectingPolygons) {
  HousePlan eight = furnished_plan();  // a figure-8 (bow tie) over room 0's square
  eight.rooms[0].polygon = {{0, 0}, {4, 4}, {4, 0}, {0, 4}};
  EXPECT_TRUE(refused(eight, "rooms[0].polygon intersects itself"));
  HousePlan lopsided = furnished_plan();  // a figure-8 with a positive signed area
  lopsided.rooms[0].polygon = {{0, 0}, {4, 0}, {0, 4}, {1, 4}};
  EXPECT_TRUE(refused(lopsided, "rooms[0].polygon intersects itself"));
  HousePlan star = furnished_plan();  // a pentagram
  std::vector<Vec2> points;
  for (int k = 0; k < 5; ++k) {
    const double a = M_PI / 2 + k * 4 * M_PI / 5;
    points.push_back({2 + 1.9 * std::cos(a), 2 + 1.9 * std::sin(a)});
  }
  star.rooms[0].polygon = points;
  EXPECT_TRUE(refused(star, "rooms[0].polygon intersects itself"));
  HousePlan twice = furnished_plan();  // the rectangle walked round twice
  twice.rooms[0].polygon = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {0, 0}, {4, 0}, {4, 4}, {0, 4}};
  EXPECT_TRUE(refused(twice, "rooms[0].polygon repeats the vertex [0, 0]"));
  HousePlan back = furnished_plan();  // an edge that runs back along the one before
  back.rooms[0].polygon = {{0, 0}, {4, 0}, {4, 4}, {4, 2}, {0, 4}};
  EXPECT_TRUE(refused(back, "rooms[0].polygon doubles back on itself at [4, 4]"));
  HousePlan outline = furnished_plan();
  outline.footprint = {{0, 0}, {8, 4}, {8, 0}, {0, 4}};
  EXPECT_TRUE(refused(outline, "footprint intersects itself"));
}

// Issue 15: 1e999 gave nlohmann's raw out_of_range.406 text without the file name.
TEST(HousePlan, NumbersBeyondADoubleNameTheFile) {
  std::string text = to_json_text(furnished_plan());
  text.replace(text.find("\"wall_height\": 2.6"), 18, "\"wall_height\": 1e999");
  const std::string message = error_of(text);
  EXPECT_EQ(message.rfind("plan.house.json: not valid JSON: number overflow", 0), 0u) << message;
  EXPECT_EQ(message.find("json.exception"), std::string::npos) << message;
}

TEST(HousePlan, LoadNamesTheMissingFile) {
  try {
    load_house_plan("/nonexistent/x.house.json");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.house.json: cannot read"),
              std::string::npos);
  }
}

TEST(Io, AtomicWriteLeavesNoTemporaryBehind) {
  const std::filesystem::path dir = std::filesystem::path(UNSCENE_TEST_TMP) / "io";
  make_directories(dir);
  write_file_atomic(dir / "a.txt", "one");
  write_file_atomic(dir / "a.txt", "two");
  EXPECT_EQ(read_file(dir / "a.txt"), "two");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_THROW(write_file_atomic("/nonexistent-dir/a.txt", "x"), Error);
}

}  // namespace
}  // namespace unscene
