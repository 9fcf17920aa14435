#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sim/distance_field.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

TEST(DistanceField, AgreesWithDetourWithinTwoPercent) {
  std::vector<double> errors;
  for (int h = 0; h < 6; ++h) {
    const auto house = House::build(generate_house(Split::val, 3, h));
    Rng rng(h);
    for (int i = 0; i < 15; ++i) {
      const Vec3 a = house->navmesh.random_point(rng);
      const DistanceField field = DistanceField::from_point(house->grid, a);
      for (int k = 0; k < 15; ++k) {
        const Vec3 b = house->navmesh.random_point(rng);
        const double detour = house->navmesh.geodesic_distance(a, b);
        if (detour < 4) continue;
        errors.push_back((field.at(b) - detour) / detour);
        EXPECT_GE(field.at(b), (a - b).norm() - 0.05);
      }
    }
  }
  ASSERT_GT(errors.size(), 300u);
  // Detour's A* corridor is itself sometimes a few percent long: the field is then shorter,
  // and a 0.025 m field agrees with the 0.1 m one, not with Detour (docs/metrics.md). So the
  // bound is on the bulk: at least 93% of pairs within 2%, no bias, no large overshoot.
  int within = 0;
  for (double e : errors) within += std::abs(e) <= 0.02;
  EXPECT_GE(within, 0.93 * static_cast<double>(errors.size()));
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(std::abs(errors[errors.size() / 2]), 0.005);
  EXPECT_LT(errors.back(), 0.035);  // the field never overshoots by much
}

class Episodes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<HousePlan> plans;
    for (int i = 0; i < 8; ++i) plans.push_back(generate_house(Split::val, 11, i));
    dir_ = new std::string(testing::write_plans("episodes", plans));
    houses_ = new HouseSet(*dir_);
    episodes_ = new std::vector<Episode>(generate_episodes(*houses_, houses_->ids(), 120, 5));
  }
  static void TearDownTestSuite() {
    delete episodes_;
    delete houses_;
    delete dir_;
  }
  static std::string* dir_;
  static HouseSet* houses_;
  static std::vector<Episode>* episodes_;
};
std::string* Episodes::dir_ = nullptr;
HouseSet* Episodes::houses_ = nullptr;
std::vector<Episode>* Episodes::episodes_ = nullptr;

TEST_F(Episodes, ConstraintsHoldForEveryEpisode) {
  ASSERT_EQ(episodes_->size(), 120u);
  for (const Episode& e : *episodes_) {
    SCOPED_TRACE(e.episode_id);
    const House& house = houses_->get(e.scene_id);
    EXPECT_TRUE(house.navmesh.is_navigable(e.start_position));
    EXPECT_FALSE(house.scene.in_room_of_type(e.start_position, e.target, 0));
    EXPECT_GE(e.geodesic_distance, 4.0);
    EXPECT_LE(e.geodesic_distance, 45.0);
    EXPECT_NEAR(house.navmesh.geodesic_distance(e.start_position, e.goal_position()),
                e.geodesic_distance, 1e-3);
    EXPECT_TRUE(house.scene.in_room_of_type(e.goal_position(), e.target, kSuccessMargin - 1e-6));
    EXPECT_TRUE(house.scene.in_room_of_type(e.aim_position, e.target, kSuccessMargin));
    int rooms_of_type = 0;
    for (const Room& r : house.plan().rooms) rooms_of_type += r.type == e.target;
    EXPECT_EQ(static_cast<int>(e.goals.size()), rooms_of_type);
  }
}

TEST_F(Episodes, GoalIsTheNearestPointOverEveryRoomOfTheType) {
  // Brute force over a 0.25 m lattice of every target room's shrunk region.
  for (size_t i = 0; i < 30; ++i) {
    const Episode& e = (*episodes_)[i];
    const House& house = houses_->get(e.scene_id);
    double best = kUnreachable;
    for (const Room& room : house.plan().rooms) {
      if (room.type != e.target) continue;
      const Rect box = bounding_rect(room.polygon);
      for (double x = box.min.x(); x <= box.max.x(); x += 0.25)
        for (double z = box.min.y(); z <= box.max.y(); z += 0.25) {
          const Vec3 p(x, 0, z);
          if (!contains_with_margin(room.polygon, {x, z}, kSuccessMargin) ||
              !house.navmesh.is_navigable(p))
            continue;
          best = std::min(best, house.navmesh.geodesic_distance(e.start_position, p));
        }
    }
    EXPECT_LE(e.geodesic_distance, best + 0.2) << e.episode_id;
  }
}

TEST(EpisodeGoal, PicksTheNearerOfTwoBedrooms) {
  const std::string dir = testing::write_plans("two_bedrooms", {testing::three_room_plan()});
  const HouseSet houses(dir);
  // Every path in this row of rooms is nearly straight; keep those episodes too.
  EpisodeSettings settings;
  settings.straight_ratio = 0;
  const auto episodes = generate_episodes(houses, houses.ids(), 40, 3, settings);
  int bedroom_episodes = 0;
  for (const Episode& e : episodes) {
    if (e.target != RoomType::bedroom) continue;
    ++bedroom_episodes;
    ASSERT_EQ(e.goals.size(), 2u);
    // The start is in the living room (x in [4, 16]); the nearer bedroom is on its side.
    const int nearer = e.start_position.x() < 10 ? 0 : 2;
    if (std::abs(e.start_position.x() - 10) > 0.5) {
      EXPECT_EQ(e.goals[0].room_id, nearer);
    }
    EXPECT_LE(
        e.geodesic_distance,
        houses.get(e.scene_id).navmesh.geodesic_distance(e.start_position, e.goals[1].position) +
            1e-6);
  }
  EXPECT_GT(bedroom_episodes, 5);
}

// From the start the locator gives the episode's own points; from the living room's other
// side, the other bedroom's.
TEST(TargetLocator, GivesTheNearestRoomOfTheTypeFromWhereTheAgentStands) {
  const std::string dir = testing::write_plans("locator", {testing::three_room_plan()});
  const HouseSet houses(dir);
  EpisodeSettings settings;
  settings.straight_ratio = 0;
  const auto episodes = generate_episodes(houses, houses.ids(), 80, 3, settings);
  int checked = 0;
  for (const Episode& e : episodes) {
    if (e.target != RoomType::bedroom || std::abs(e.start_position.x() - 10) < 1) continue;
    const House& house = houses.get(e.scene_id);
    const TargetLocator locator(house, e.target);
    const std::optional<TargetPoints> here = locator.from(e.start_position);
    ASSERT_TRUE(here.has_value());
    EXPECT_NEAR((here->goal - e.goal_position()).norm(), 0, 1e-6) << e.episode_id;
    EXPECT_NEAR((here->aim - e.aim_position).norm(), 0, 1e-6) << e.episode_id;
    // The mirror image of the start across the living room's middle (x = 10) is nearer the
    // other bedroom: its points lie on that side, the aim inside the bedroom (x < 4 or > 16).
    const Vec3 mirrored(20 - e.start_position.x(), e.start_position.y(), e.start_position.z());
    const std::optional<TargetPoints> there = locator.from(mirrored);
    ASSERT_TRUE(there.has_value());
    const bool left = e.start_position.x() < 10;
    EXPECT_EQ(here->goal.x() < 10, left) << e.episode_id;
    EXPECT_EQ(there->goal.x() < 10, !left) << e.episode_id;
    EXPECT_TRUE(there->aim.x() < 4 || there->aim.x() > 16) << e.episode_id;
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

TEST_F(Episodes, TargetTypesAreBalanced) {
  std::array<int, kNumTargetTypes> counts{};
  for (const Episode& e : *episodes_) ++counts[index_of(e.target)];
  for (int c : counts) EXPECT_NEAR(c, 24, 6);
}

TEST_F(Episodes, SameSeedSameEpisodes) {
  const auto again = generate_episodes(*houses_, houses_->ids(), 120, 5);
  EXPECT_EQ(episodes_to_json(again), episodes_to_json(*episodes_));
  EXPECT_NE(episodes_to_json(generate_episodes(*houses_, houses_->ids(), 10, 6)),
            episodes_to_json(std::vector<Episode>(episodes_->begin(), episodes_->begin() + 10)));
}

TEST_F(Episodes, FileRoundTripsInHabitatLayout) {
  const std::filesystem::path path = std::filesystem::path(UNSCENE_TEST_TMP) / "episodes.json.gz";
  save_episodes(*episodes_, path);
  const auto loaded = load_episodes(path);
  EXPECT_EQ(episodes_to_json(loaded), episodes_to_json(*episodes_));
  const auto j = nlohmann::json::parse(gzip_decompress(read_file(path), path.string()));
  const auto& first = j.at("episodes").at(0);
  for (const char* key :
       {"episode_id", "scene_id", "start_position", "start_rotation", "goals", "info"})
    EXPECT_TRUE(first.contains(key)) << key;
  for (const char* key : {"position", "radius", "room_id", "room_name"})
    EXPECT_TRUE(first["goals"][0].contains(key));
  EXPECT_TRUE(first["info"].contains("geodesic_distance"));
  EXPECT_TRUE(first["info"].contains("target_room_type"));
  check_episodes_against_houses(loaded, *houses_, path.string());
}

std::string refusal(const std::string& json_text, const HouseSet* houses = nullptr) {
  try {
    const auto episodes = episodes_from_json(json_text, "val.json.gz");
    if (houses) check_episodes_against_houses(episodes, *houses, "val.json.gz");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(Episodes, LoaderRefusesBadEpisodesNamingFileEpisodeAndField) {
  const std::string good = episodes_to_json({(*episodes_)[0]});
  EXPECT_EQ(refusal(good, houses_), "");
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  const Episode& e = (*episodes_)[0];
  const std::string scene = "\"scene_id\":\"" + e.scene_id + "\"";
  EXPECT_EQ(refusal(edit(scene, "\"scene_id\":\"nowhere\""), houses_),
            "val.json.gz: episode 0: field 'scene_id' names an unknown house 'nowhere'");
  Episode off = e;
  off.start_position.x() += 50;
  EXPECT_EQ(refusal(episodes_to_json({off}), houses_),
            "val.json.gz: episode 0: field 'start_position' is off the navmesh");
  EXPECT_EQ(refusal(edit("\"start_position\":[", "\"start_position\":[1,")),
            "val.json.gz: episode 0: field 'start_position' must be three numbers [x, y, z]");
  EXPECT_EQ(refusal(edit("\"start_rotation\":[0.0", "\"start_rotation\":[0.5")),
            "val.json.gz: episode 0: field 'start_rotation' is not a unit rotation about +Y");
  EXPECT_EQ(
      refusal(edit("\"target_room_type\":\"", "\"target_room_type\":\"garage"))
          .rfind("val.json.gz: episode 0: field 'info.target_room_type' names an unknown room type",
                 0),
      0u);
  EXPECT_EQ(refusal(edit("\"scene_id\"", "\"scene\"")),
            "val.json.gz: episode 0: field 'scene_id' is missing");
  const std::string zipped = gzip_compress(good);
  try {
    gzip_decompress(zipped.substr(0, zipped.size() / 2), "val.json.gz");
    FAIL() << "expected an error";
  } catch (const Error& err) {
    EXPECT_STREQ(err.what(), "val.json.gz: truncated gzip data");
  }
}

}  // namespace
}  // namespace unscene

// Issue 15, section 4 (fuzz_episodes_json): a number beyond a double escaped the loader as
// nlohmann's out_of_range.406 ("terminate called after throwing ..." in the fuzzer), its
// message without the file.
namespace unscene {
namespace {

// A few kilobytes that inflate to 64 MB are refused at the bound, before the memory is
// taken: the error names the file.
TEST(Gzip, DataInflatingBeyondItsBoundIsAnErrorNamingTheFile) {
  const std::string bomb = gzip_compress(std::string(64 << 20, '\0'));
  ASSERT_LT(bomb.size(), 100000u);
  try {
    gzip_decompress(bomb, "bomb.json.gz", 1 << 20);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("bomb.json.gz: gzip data inflates beyond 1048576 bytes", 0), 0u)
        << e.what();
  }
  EXPECT_EQ(gzip_decompress(bomb, "bomb.json.gz").size(), size_t{64} << 20);  // under 1 GiB
}

// zlib counts in 32 bits, so data is handed to it in pieces (of 1 GiB; here of 1000 bytes to
// exercise the path): a 5 GB training file was once cut to its size modulo 2^32.
TEST(Gzip, DataGivenToZlibInPiecesComesBackWholeAndTheSame) {
  std::string data;
  uint64_t state = 7;
  for (int i = 0; i < 3 << 20; ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    data.push_back(static_cast<char>((state >> 59) + (i % 7 == 0 ? 'a' : 'A')));
  }
  const std::string whole = gzip_compress(data);
  const std::string pieces = gzip_compress(data, 1000);
  EXPECT_EQ(pieces, whole);
  EXPECT_EQ(gzip_decompress(pieces, "pieces.gz"), data);
  EXPECT_EQ(gzip_compress(std::string(), 1000), gzip_compress(std::string()));
  EXPECT_EQ(gzip_decompress(gzip_compress(std::string()), "empty.gz"), "");
}

// A gzip file written a piece at a time holds the bytes gzip_compress gives for the whole,
// appears under its name only when committed, and a writer abandoned half-way leaves what
// the name held before and no temporary file.
TEST(Gzip, AFileWrittenInPiecesIsTheWholeCompressedAndAppearsOnlyWhenCommitted) {
  const std::filesystem::path dir = testing::scratch_dir("gzip-writer");
  const std::filesystem::path path = dir / "data.gz";
  std::string data;
  for (int i = 0; i < 200000; ++i) data += std::to_string(i * 7919 % 10007) + ",";
  {
    GzipFileWriter writer(path);
    for (size_t at = 0; at < data.size(); at += 4099) writer.write(data.substr(at, 4099));
    EXPECT_FALSE(std::filesystem::exists(path));
    writer.commit();
  }
  EXPECT_EQ(read_file(path), gzip_compress(data));
  {
    GzipFileWriter abandoned(path);
    abandoned.write("something else");
  }
  EXPECT_EQ(gzip_decompress(read_file(path), path.string()), data);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
}

TEST(EpisodesFile, ANumberBeyondADoubleIsAnErrorNamingTheFile) {
  // The fuzzer's input, tests/fuzz/regressions/episodes_json/number-overflow.json.
  const std::string text = read_file(std::string(UNSCENE_TEST_DATA) +
                                     "/../fuzz/regressions/episodes_json/number-overflow.json");
  try {
    episodes_from_json(text, "val.json.gz");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "val.json.gz: not valid JSON: number overflow parsing '-1e999'");
  }
  const std::string path = testing::scratch_dir("episodes-overflow") + "/val.json.gz";
  write_file_atomic(path, gzip_compress(text));
  EXPECT_THROW(load_episodes(path), Error);
}

}  // namespace
}  // namespace unscene
