// RoomNav-v1 episode files (the paper's RoomNav fork of habitat-api): written from our
// episodes and read back alike, told from ours by content, and read as the fork wrote them,
// room boxes with their z pair either way round.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "sim/mp3d_scene.h"
#include "sim/roomnav_dataset.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

class RoomNavDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto house = House::build(generate_house(Split::val, 21, 0));
    dir_ = new std::string(testing::scratch_dir("roomnav-scenes"));
    export_mp3d_scene(*house, *dir_);
    houses_ = new HouseSet(*dir_);
    episodes_ = new std::vector<Episode>(generate_episodes(*houses_, houses_->ids(), 10, 4));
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
std::string* RoomNavDataset::dir_ = nullptr;
HouseSet* RoomNavDataset::houses_ = nullptr;
std::vector<Episode>* RoomNavDataset::episodes_ = nullptr;

TEST_F(RoomNavDataset, WritesTheForksLayout) {
  const json j = json::parse(roomnav_episodes_to_json(*episodes_, *houses_));
  const json& e = j["episodes"][0];
  const Episode& ours = episodes_->front();
  EXPECT_EQ(e["scene_id"], ours.scene_id + "/" + ours.scene_id + ".glb");
  EXPECT_EQ(e["start_rotation"][0], 0.0);
  EXPECT_NEAR(e["start_rotation"][1].get<double>(), std::sin(ours.start_yaw / 2), 1e-9);
  EXPECT_NEAR(e["info"]["geodesic_distance"].get<double>(), ours.geodesic_distance, 1e-4);
  // Goals carry only what the fork's RoomGoal takes.
  for (const json& goal : e["goals"]) {
    std::set<std::string> keys;
    for (const auto& [key, value] : goal.items()) keys.insert(key);
    EXPECT_EQ(keys, (std::set<std::string>{"position", "radius", "room_aabb", "room_name"}));
  }
  const json& goal = e["goals"][0];
  EXPECT_EQ(goal["room_name"], roomnav_room_name(ours.target));
  // [x_min, z_min, x_max, z_max]: centre +- size / 2 with Habitat's negative z size.
  const Rect box =
      bounding_rect(houses_->get(ours.scene_id).plan().rooms[ours.goals[0].room_id].polygon);
  EXPECT_NEAR(goal["room_aabb"][0].get<double>(), box.min.x(), 1e-4);
  EXPECT_NEAR(goal["room_aabb"][1].get<double>(), box.min.y(), 1e-4);
  EXPECT_NEAR(goal["room_aabb"][2].get<double>(), box.max.x(), 1e-4);
  EXPECT_NEAR(goal["room_aabb"][3].get<double>(), box.max.y(), 1e-4);
  EXPECT_EQ(roomnav_room_name(RoomType::living_room), "living room");
  EXPECT_EQ(*parse_roomnav_room_name("dining room"), RoomType::dining_room);
}

TEST_F(RoomNavDataset, RoundTripsThroughLoadEpisodes) {
  const fs::path path = fs::path(testing::scratch_dir("roomnav-file")) / "val.json.gz";
  save_roomnav_episodes(*episodes_, *houses_, path);
  const std::vector<Episode> back = load_episodes(path);  // recognised by content
  ASSERT_EQ(back.size(), episodes_->size());
  for (size_t i = 0; i < back.size(); ++i) {
    const Episode &a = (*episodes_)[i], &b = back[i];
    EXPECT_EQ(a.episode_id, b.episode_id);
    EXPECT_EQ(a.scene_id, b.scene_id);
    EXPECT_EQ(a.target, b.target);
    EXPECT_LT((a.start_position - b.start_position).norm(), 1e-4);
    EXPECT_NEAR(wrap_angle(a.start_yaw - b.start_yaw), 0, 1e-9);
    EXPECT_NEAR(a.geodesic_distance, b.geodesic_distance, 1e-4);
    EXPECT_LT((a.aim_position - b.aim_position).norm(), 1e-4);
    ASSERT_EQ(a.goals.size(), b.goals.size());
    for (size_t g = 0; g < a.goals.size(); ++g) {
      EXPECT_EQ(a.goals[g].room_id, b.goals[g].room_id);
      EXPECT_EQ(a.goals[g].room_type, b.goals[g].room_type);
      EXPECT_LT((a.goals[g].position - b.goals[g].position).norm(), 1e-4);
    }
  }
  check_episodes_against_houses(back, *houses_, path.string());
}

TEST_F(RoomNavDataset, ReadsTheForksOwnFilesWithEitherZOrder) {
  // As the fork's generator writes: one goal, no room ids, no aim point, ids as integers
  // nowhere; one box with its z pair as Habitat's negative size gives it, one the other way.
  json list = json::array();
  for (size_t i = 0; i < 2; ++i) {
    const Episode& e = (*episodes_)[i];
    const Rect box =
        bounding_rect(houses_->get(e.scene_id).plan().rooms[e.goals[0].room_id].polygon);
    const json aabb = i == 0 ? json::array({box.min.x(), box.min.y(), box.max.x(), box.max.y()})
                             : json::array({box.min.x(), box.max.y(), box.max.x(), box.min.y()});
    const auto q = yaw_to_quaternion(e.start_yaw);
    list.push_back(
        {{"episode_id", std::to_string(i)},
         {"scene_id", "data/scene_datasets/mp3d/" + e.scene_id + "/" + e.scene_id + ".glb"},
         {"start_position", {e.start_position.x(), e.start_position.y(), e.start_position.z()}},
         {"start_rotation", {q[0], q[1], q[2], q[3]}},
         {"goals",
          {{{"position",
             {e.goals[0].position.x(), e.goals[0].position.y(), e.goals[0].position.z()}},
            {"radius", nullptr},
            {"room_aabb", aabb},
            {"room_name", roomnav_room_name(e.target)}}}},
         {"shortest_paths", nullptr},
         {"info", {{"geodesic_distance", e.geodesic_distance}}}});
  }
  const std::string text = json({{"episodes", list}}).dump();
  const std::vector<Episode> read = episodes_from_json(text, "fork.json");
  ASSERT_EQ(read.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(read[i].scene_id, (*episodes_)[i].scene_id);
    EXPECT_EQ(read[i].target, (*episodes_)[i].target);
    EXPECT_EQ(read[i].goals[0].room_id, -1);
    EXPECT_DOUBLE_EQ(read[i].goals[0].radius, kSuccessMargin);
    EXPECT_EQ(read[i].aim_position, read[i].goals[0].position);
  }
  check_episodes_against_houses(read, *houses_, "fork.json");
  const Rect a = roomnav_room_box({1, 5, 3, 2}), b = roomnav_room_box({1, 2, 3, 5});
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.min, Vec2(1, 2));
  EXPECT_EQ(a.max, Vec2(3, 5));
}

TEST_F(RoomNavDataset, BadFieldsAreNamed) {
  std::string text = roomnav_episodes_to_json({episodes_->front()}, *houses_);
  const std::string name = "\"room_name\":\"" + roomnav_room_name(episodes_->front().target) + "\"";
  ASSERT_NE(text.find(name), std::string::npos);
  std::string bad = text;
  bad.replace(bad.find(name), name.size(), "\"room_name\":\"garage\"");
  try {
    episodes_from_json(bad, "bad.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "bad.json: episode 0: field 'goals[0].room_name' names no RoomNav target room "
              "'garage'");
  }
  bad = text;
  const size_t box = bad.find("\"room_aabb\":[");
  bad.replace(box, bad.find(']', box) - box + 1, "\"room_aabb\":[1,2,1,4]");
  EXPECT_THROW(episodes_from_json(bad, "bad.json"), Error);
  // A goal placed in no room of its type is refused against the houses.
  std::vector<Episode> moved = episodes_from_json(text, "x.json");
  moved[0].goals[0].room_id = -1;
  moved[0].goals[0].position = moved[0].start_position;
  EXPECT_THROW(check_episodes_against_houses(moved, *houses_, "x.json"), Error);
}

}  // namespace
}  // namespace unscene
