#include <gtest/gtest.h>

#include <map>

#include "agent/geodesic_follower.h"
#include "agent/presets.h"
#include "agent/random_agent.h"
#include "sim/env.h"
#include "sim/error.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

Episode bedroom_episode(const House& house) {
  Episode e;
  e.episode_id = "0";
  e.scene_id = house.plan().id;
  e.start_position = Vec3(9, 0, 3);
  e.start_yaw = 0;  // facing -Z, sideways to the goal
  e.target = RoomType::bedroom;
  e.goals = {{Vec3(3.8, 0, 2), kSuccessMargin, 0, RoomType::bedroom}};
  e.geodesic_distance = house.navmesh.geodesic_distance(e.start_position, e.goals[0].position);
  e.aim_position = Vec3(3.5, 0, 2);
  return e;
}

TEST(RandomAgent, UniformActionsThenStopAfterSixty) {
  RandomAgent agent(7);
  agent.reset(Observation{});
  std::map<Action, int> counts;
  for (int i = 0; i < 60; ++i) ++counts[agent.act(Observation{})];
  EXPECT_EQ(counts[Action::stop], 0);
  for (Action a : {Action::move_forward, Action::turn_left, Action::turn_right})
    EXPECT_NEAR(counts[a], 20, 9);
  EXPECT_EQ(agent.act(Observation{}), Action::stop);
  RandomAgent same(7), other(8);
  same.reset(Observation{});
  other.reset(Observation{});
  int differ = 0;
  RandomAgent replay(7);
  replay.reset(Observation{});
  for (int i = 0; i < 60; ++i) {
    const Action a = same.act(Observation{});
    EXPECT_EQ(a, replay.act(Observation{}));
    differ += a != other.act(Observation{});
  }
  EXPECT_GT(differ, 10);
}

TEST(ShortestPath, StopsAsSoonAsItIsInsideTheTargetRegion) {
  const auto house = House::build(testing::three_room_plan());
  const Episode e = bedroom_episode(*house);
  Env env(*house);
  Observation o = env.reset(e);
  auto agent = make_agent({"shortest-path", "oracle"}, env.ground_truth(), 1);
  agent->reset(o);
  while (!env.done()) {
    const bool inside_before = env.ground_truth().in_target_region(env.pose().position);
    const Action a = agent->act(o);
    EXPECT_EQ(a == Action::stop, inside_before);
    o = env.step(a);
  }
  const EpisodeMetrics m = env.metrics();
  EXPECT_TRUE(m.success);
  EXPECT_GT(m.spl, 0.9);
  EXPECT_EQ(m.collisions, 0);
}

TEST(GeodesicFollower, ReachesAPointAroundACornerAndStopsWithinItsRadius) {
  const auto house = House::build(testing::three_room_plan());
  Episode e = bedroom_episode(*house);
  Env env(*house);
  env.reset(e);
  GeodesicFollower follower(env.ground_truth());
  const Vec3 goal(1.0, 0, 3.5);  // the far corner of the left bedroom, behind the wall
  int steps = 0;
  while (!env.done() && steps < 200) {
    const Action a = follower.next(env.pose(), goal);
    env.step(a);
    ++steps;
    if (a == Action::stop) break;
  }
  EXPECT_TRUE(env.done());
  EXPECT_LT(house->navmesh.geodesic_distance(env.pose().position, goal), follower.goal_radius());
  const double l = house->navmesh.geodesic_distance(e.start_position, goal);
  EXPECT_LT(env.metrics().path_length, 1.1 * l);
}

TEST(Presets, UnknownNamesAreUsageErrors) {
  EXPECT_THROW(check_agent_options({"teleport", "oracle"}), UsageError);
  EXPECT_THROW(check_agent_options({"random", "warp"}), UsageError);
  AgentOptions missing("gtpoint+pointnav", "policy");
  missing.policy = "/nonexistent/policy.pt";
  EXPECT_THROW(check_agent_options(missing), Error);
  EXPECT_NO_THROW(check_agent_options({"gtpoint+pointnav", "policy"}));
  EXPECT_NO_THROW(check_agent_options({"gtpoint+pointnav", "oracle"}));
  EXPECT_NO_THROW(check_agent_options({"gtpoint+pointnav", "planner"}));
}

}  // namespace
}  // namespace unscene
