#include <gtest/gtest.h>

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
