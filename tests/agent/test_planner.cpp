#include <gtest/gtest.h>

#include "agent/depth_planner.h"
#include "agent/room_nav_agent.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

RendererSensors embree_sensors(const House& house, int size = 128) {
  CameraSettings camera;
  camera.width = camera.height = size;
  return RendererSensors(make_renderer("embree", house.scene, camera));
}

Episode living_room_start(const House& house, double yaw) {
  Episode e;
  e.episode_id = "0";
  e.scene_id = house.plan().id;
  e.start_position = Vec3(1.5, 0, 3);
  e.start_yaw = yaw;
  e.target = RoomType::bedroom;
  e.goals = {{Vec3(6.5, 0, 2.5), kSuccessMargin, 0, RoomType::bedroom}};
  e.geodesic_distance = house.navmesh.geodesic_distance(e.start_position, e.goals[0].position);
  e.aim_position = e.goals[0].position;
  return e;
}

// The two-room house: the goal lies in the bedroom, behind the shared wall, reachable only
// through the 0.9 m doorway at z = 0.8. The planner sees only depth, GPS and compass.
TEST(DepthPlanner, ReachesAGoalAcrossADoorway) {
  const auto house = House::build(testing::two_room_plan());
  for (double yaw : {0.0, -1.5708, 3.1416}) {
    SCOPED_TRACE(yaw);
    auto sensors = embree_sensors(*house);
    Env env(*house, &sensors);
    const Episode e = living_room_start(*house, yaw);
    Observation o = env.reset(e);
    const Eigen::Vector2d goal = EpisodeFrame(e.start_pose()).from_world(e.goals[0].position);
    DepthPlanner planner;
    Action a = Action::move_forward;
    while (!env.done() && a != Action::stop) o = env.step(a = planner.act(o, goal));
    EXPECT_EQ(a, Action::stop);
    const Vec3 p = env.pose().position;
    EXPECT_LT(std::hypot(p.x() - 6.5, p.z() - 2.5), 0.3);
    EXPECT_TRUE(env.ground_truth().in_target_region(p));
    EXPECT_LT(env.metrics().path_length, 2.0 * e.geodesic_distance);
    // It mapped the shared wall at x = 4 away from the doorway.
    const Eigen::Vector2d w = EpisodeFrame(e.start_pose()).from_world(Vec3(4.0, 0, 3.0));
    const Cell wall = planner.grid().world_to_cell(Vec2(w.x(), w.y()));
    int occupied = 0;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc)
        occupied += planner.cells()[planner.grid().index({wall.row + dr, wall.col + dc})] == 2;
    EXPECT_GT(occupied, 0);
  }
}

TEST(DepthPlanner, StopsAtOnceWithinItsGoalRadius) {
  DepthPlanner planner;
  Observation o;
  o.gps = {1.0, 2.0};
  EXPECT_EQ(planner.act(o, {1.1, 2.05}), Action::stop);
}

// A predictor that counts its calls, and a navigator that always steps forward.
struct CountingPredictor : PointPredictor {
  int calls = 0;
  std::vector<int> steps;
  Eigen::Vector2d predict(const Observation& o, const BeliefMaps*) override {
    ++calls;
    steps.push_back(o.step);
    return {static_cast<double>(calls), 0};
  }
};
struct ForwardNavigator : Navigator {
  void reset() override {}
  Action act(const Observation&, const Eigen::Vector2d&) override { return Action::move_forward; }
};

TEST(RoomNavAgent, PredictsEverySixStepsAndFreezesAfterSixty) {
  auto predictor = std::make_unique<CountingPredictor>();
  CountingPredictor* counter = predictor.get();
  RoomNavAgent agent(nullptr, std::move(predictor), std::make_unique<ForwardNavigator>());
  Observation o;
  agent.reset(o);
  for (int t = 0; t < 100; ++t) {
    o.step = t;
    agent.act(o);
  }
  EXPECT_EQ(counter->steps, (std::vector<int>{0, 6, 12, 18, 24, 30, 36, 42, 48, 54}));
  EXPECT_EQ(agent.debug().predicted_point->x(), 10);
  EXPECT_FALSE(agent.debug().beliefs.has_value());
}

}  // namespace
}  // namespace unscene
