#include <gtest/gtest.h>

#include "agent/depth_planner.h"
#include "agent/room_nav_agent.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/error.h"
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

// A goal that jitters (two places 0.5 m apart, six steps at each in turn, as a point predicted
// again every six steps does) is one goal to a planner whose same_goal is 1 m: an agent that
// gets no nearer gives up once its patience (100 steps) runs out. Taken for a new goal at
// each move, it would never give up.
TEST(DepthPlanner, AGoalMovedLessThanSameGoalKeepsItsPatience) {
  auto steps_until_stop = [](double same_goal) {
    DepthPlannerSettings s;
    s.same_goal = same_goal;
    DepthPlanner planner(s);
    Observation o;
    o.gps = {0.0, 0.0};
    for (int t = 0; t < 500; ++t) {
      const Eigen::Vector2d goal(5.0, (t / 6) % 2 ? 0.5 : 0.0);
      if (planner.act(o, goal) == Action::stop) return t;
    }
    return -1;
  };
  EXPECT_EQ(steps_until_stop(0.2), -1);
  const int t = steps_until_stop(1.0);
  EXPECT_GE(t, 100);
  EXPECT_LE(t, 110);
}

// An agent held on the spot in every direction (by obstacles its depth image does not show)
// learns from its bumps that it cannot move: the cells next to it that stopped it are
// obstacles it is never planned into, so it gives up at once instead of pushing forward
// against the same obstacle until its patience runs out.
TEST(DepthPlanner, AnAgentBoxedInByWhatItBumpedIntoStops) {
  DepthPlanner planner;
  Observation o;
  o.width = o.height = 16;
  o.depth.assign(16 * 16, 1.0f);  // nothing within the sensor's range
  o.gps = {0.0, 0.0};
  const Eigen::Vector2d goal(3.0, 1.0);
  int forward = 0, t = 0;
  for (; t < 300; ++t) {
    const Action a = planner.act(o, goal);
    if (a == Action::stop) break;
    if (a == Action::move_forward) ++forward;  // and the agent does not move
    if (a == Action::turn_left) o.compass += 10 * M_PI / 180;
    if (a == Action::turn_right) o.compass -= 10 * M_PI / 180;
  }
  EXPECT_LT(t, 300);
  EXPECT_LE(forward, 40) << "forward steps against the same obstacles";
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

// The tracker keeps the agent's schedule without a navigator, and its point is the latest
// prediction; a reset starts the schedule again.
TEST(PointTracker, PredictsOnTheAgentsScheduleAndResetsWithTheEpisode) {
  auto predictor = std::make_unique<CountingPredictor>();
  CountingPredictor* counter = predictor.get();
  PointTracker tracker(nullptr, std::move(predictor), PointSchedule{4, 10});
  Observation o;
  tracker.reset();
  std::vector<double> points;
  for (int t = 1; t < 16; ++t) {  // starting at 1: the first update predicts whatever the step
    o.step = t;
    points.push_back(tracker.update(o).x());
  }
  EXPECT_EQ(counter->steps, (std::vector<int>{1, 4, 8}));
  EXPECT_EQ(points.front(), 1);
  EXPECT_EQ(points[3], 2);  // step 4
  EXPECT_EQ(points.back(), 3);
  tracker.reset();
  o.step = 13;
  EXPECT_EQ(tracker.update(o).x(), 4) << "a reset forgets the point";
}

// Maps that give every type's room class `room` in every cell, the rest to class 1.
BeliefMaps uniform_maps(float room) {
  BeliefMaps b(64);
  for (int type = 0; type < kNumTargetTypes; ++type)
    for (int row = 0; row < 64; ++row)
      for (int col = 0; col < 64; ++col) {
        b.at(type, 1, row, col) = 1 - room;
        b.at(type, 2, row, col) = room;
      }
  return b;
}

TEST(StopCheck, ExcludingAPlaceEmptiesTheTargetRoomClassAroundItAlone) {
  const BeliefMaps maps = uniform_maps(0.6f);
  // The agent at (1, 1) heading 90 degrees left of the start; the place 2 m to its right.
  const Eigen::Vector2d gps(1, 1);
  const double compass = 1.5707963;
  const Eigen::Vector2d place = from_agent_frame(gps, compass, {0, 2});
  const BeliefMaps out = exclude_places(maps, RoomType::kitchen, gps, compass, {place}, 1.0);
  const int kitchen = static_cast<int>(index_of(RoomType::kitchen));
  // 2 m right of the centre is 4.9 cells: column 36.4, rows 31 and 32.
  for (int row : {31, 32})
    for (int col : {35, 36, 37}) {
      EXPECT_FLOAT_EQ(out.at(kitchen, 2, row, col), 0) << row << " " << col;
      EXPECT_FLOAT_EQ(out.at(kitchen, 1, row, col), 1) << row << " " << col;
    }
  // Beyond the radius, and the other types, keep their beliefs.
  EXPECT_FLOAT_EQ(out.at(kitchen, 2, 31, 31), 0.6f);
  EXPECT_FLOAT_EQ(out.at(kitchen, 2, 26, 36), 0.6f);
  EXPECT_FLOAT_EQ(out.at(static_cast<int>(index_of(RoomType::bedroom)), 2, 31, 36), 0.6f);
}

TEST(StopCheck, TheBeliefHereIsTheMeanOfTheFourCentreCells) {
  BeliefMaps maps = uniform_maps(0);
  const int bedroom = static_cast<int>(index_of(RoomType::bedroom));
  maps.at(bedroom, 2, 31, 31) = 1;
  maps.at(bedroom, 2, 32, 32) = 0.6f;
  maps.at(bedroom, 2, 30, 30) = 1;  // not under the agent
  EXPECT_FLOAT_EQ(target_belief_here(maps, RoomType::bedroom), 0.4f);
  EXPECT_FLOAT_EQ(target_belief_here(maps, RoomType::kitchen), 0);
}

struct FixedMapper : Mapper {
  BeliefMaps maps;
  explicit FixedMapper(BeliefMaps m) : maps(std::move(m)) {}
  void reset() override {}
  BeliefMaps update(const Observation&) override { return maps; }
};
// Records the belief of the room class under the agent in the maps it is handed.
struct RecordingPredictor : PointPredictor {
  std::vector<float> seen_here;
  Eigen::Vector2d predict(const Observation& o, const BeliefMaps* beliefs) override {
    seen_here.push_back(target_belief_here(*beliefs, o.target));
    return o.gps;
  }
};
struct StoppingNavigator : Navigator {
  void reset() override {}
  Action act(const Observation&, const Eigen::Vector2d&) override { return Action::stop; }
};

TEST(StopCheck, AStopWhereTheMapsSeeAnotherRoomIsRefusedUntilTheLimit) {
  StopCheck check;
  check.enabled = true;
  check.max_refusals = 2;
  auto predictor = std::make_unique<RecordingPredictor>();
  RecordingPredictor* recorder = predictor.get();
  RoomNavAgent agent(std::make_unique<FixedMapper>(uniform_maps(0.3f)), std::move(predictor),
                     std::make_unique<StoppingNavigator>(), {}, check);
  Observation o;
  o.target = RoomType::bedroom;
  agent.reset(o);
  std::vector<Action> actions;
  for (int t = 1; t <= 3; ++t) {  // no point is due on these steps
    o.step = t;
    actions.push_back(agent.act(o));
  }
  // Refused twice (the navigator, with nothing better, still stops: the agent turns), then
  // honoured.
  EXPECT_EQ(actions, (std::vector<Action>{Action::turn_left, Action::turn_left, Action::stop}));
  // The first point came from the maps as they are; after a refusal, the place is excluded.
  EXPECT_EQ(recorder->seen_here, (std::vector<float>{0.3f, 0.0f, 0.0f}));
}

TEST(StopCheck, AStopWhereTheMapsSeeTheTargetIsHonoured) {
  StopCheck check;
  check.enabled = true;
  RoomNavAgent agent(std::make_unique<FixedMapper>(uniform_maps(0.7f)),
                     std::make_unique<RecordingPredictor>(), std::make_unique<StoppingNavigator>(),
                     {}, check);
  Observation o;
  agent.reset(o);
  EXPECT_EQ(agent.act(o), Action::stop);
}

struct WalkingNavigator : Navigator {
  void reset() override {}
  Action act(const Observation&, const Eigen::Vector2d&) override { return Action::move_forward; }
};

TEST(StopCheck, StopsOnTheWayOnlyWhereTheMapsSeeTheTargetAtTheThreshold) {
  StopCheck check;
  check.enabled = true;
  check.stop_above = 0.7f;
  for (float belief : {0.6f, 0.7f}) {
    RoomNavAgent agent(std::make_unique<FixedMapper>(uniform_maps(belief)),
                       std::make_unique<RecordingPredictor>(), std::make_unique<WalkingNavigator>(),
                       {}, check);
    Observation o;
    agent.reset(o);
    EXPECT_EQ(agent.act(o), belief >= 0.7f ? Action::stop : Action::move_forward) << belief;
  }
  // By default the agent walks on to its point, whatever its maps say.
  RoomNavAgent walking(std::make_unique<FixedMapper>(uniform_maps(1.0f)),
                       std::make_unique<RecordingPredictor>(), std::make_unique<WalkingNavigator>(),
                       {}, StopCheck{true});
  Observation o;
  walking.reset(o);
  EXPECT_EQ(walking.act(o), Action::move_forward);
}

// Maps whose target-type room is the block of crop rows [row0, row1) and columns
// [col0, col1), certain; everything else the house outside it.
BeliefMaps room_block(RoomType target, int row0, int row1, int col0, int col1) {
  BeliefMaps b = uniform_maps(0);
  const int type = static_cast<int>(index_of(target));
  for (int row = row0; row < row1; ++row)
    for (int col = col0; col < col1; ++col) {
      b.at(type, 1, row, col) = 0;
      b.at(type, 2, row, col) = 1;
    }
  return b;
}

TEST(StopCheck, DeeperInsideIsTheNearestPlaceTheMarginInsideTheRoom) {
  // The room's edge runs between columns 31 and 32, under the agent: it stands on the
  // doorstep of a room to its right (columns 32-44, rows 20-44).
  const BeliefMaps maps = room_block(RoomType::bathroom, 20, 45, 32, 45);
  const Eigen::Vector2d gps(2, -1);
  const double compass = 0.7;
  const std::optional<Eigen::Vector2d> deeper =
      deeper_inside(maps, RoomType::bathroom, gps, compass, 0.5f, 0.75, 2.0);
  ASSERT_TRUE(deeper.has_value());
  // The cell centre one column in from the edge: rows 31 or 32, column 33, so 0.2 m ahead or
  // behind and 0.61 m to the right.
  const Eigen::Vector2d local = to_agent_frame(gps, compass, *deeper);
  EXPECT_NEAR(std::abs(local.x()), 0.203, 1e-3);
  EXPECT_NEAR(local.y(), 1.5 * 26.0 / 64, 1e-3);
  // Deep inside already, or with no such place in reach, nothing.
  EXPECT_FALSE(deeper_inside(room_block(RoomType::bathroom, 20, 45, 20, 45), RoomType::bathroom,
                             gps, compass, 0.5f, 0.75, 2.0));
  EXPECT_FALSE(deeper_inside(room_block(RoomType::bathroom, 20, 45, 40, 45), RoomType::bathroom,
                             gps, compass, 0.5f, 0.75, 2.0));
  // A room a cell wide has no place 0.75 m inside it.
  EXPECT_FALSE(deeper_inside(room_block(RoomType::bathroom, 20, 45, 32, 33), RoomType::bathroom,
                             gps, compass, 0.5f, 0.75, 2.0));
  EXPECT_THROW(deeper_inside(maps, RoomType::bathroom, gps, compass, 0.5f, 0.1, 2.0), Error);
}

// Stops at the point it stands on, and walks towards any other; records the goals.
struct StopsWhereItStandsNavigator : Navigator {
  std::vector<Eigen::Vector2d> goals;
  void reset() override {}
  Action act(const Observation& o, const Eigen::Vector2d& goal) override {
    goals.push_back(goal);
    return (goal - o.gps).norm() < 1e-9 ? Action::stop : Action::move_forward;
  }
};

TEST(StopCheck, AStopOnTheRoomsEdgeWalksTheMarginInsideFirst) {
  StopCheck check;
  check.enabled = true;
  check.inside_margin = 0.75;
  check.settle_steps = 3;
  // The belief under the agent passes the check (two of the four centre cells: 0.5); the
  // predicted point is where it stands, so its navigator stops at once.
  const BeliefMaps maps = room_block(RoomType::bathroom, 20, 45, 32, 45);
  auto navigator = std::make_unique<StopsWhereItStandsNavigator>();
  StopsWhereItStandsNavigator* nav = navigator.get();
  RoomNavAgent agent(std::make_unique<FixedMapper>(maps), std::make_unique<RecordingPredictor>(),
                     std::move(navigator), {}, check);
  Observation o;
  o.target = RoomType::bathroom;
  o.gps = {2, -1};
  o.compass = 0.7;
  agent.reset(o);
  std::vector<Action> actions;
  for (int t = 1; t <= 3; ++t) {  // the agent is held where it stands
    o.step = t;
    actions.push_back(agent.act(o));
  }
  // It walks to the place inside for its three settling steps, the last of them a STOP.
  EXPECT_EQ(actions,
            (std::vector<Action>{Action::move_forward, Action::move_forward, Action::stop}));
  ASSERT_EQ(nav->goals.size(), 4u);
  const Eigen::Vector2d inside = to_agent_frame(o.gps, o.compass, nav->goals[1]);
  EXPECT_NEAR(inside.y(), 1.5 * 26.0 / 64, 1e-3);
  EXPECT_EQ(nav->goals[3], nav->goals[1]);
  // Without the margin, the same stop is honoured where it is.
  check.inside_margin = 0;
  RoomNavAgent plain(std::make_unique<FixedMapper>(maps), std::make_unique<RecordingPredictor>(),
                     std::make_unique<StopsWhereItStandsNavigator>(), {}, check);
  plain.reset(o);
  EXPECT_EQ(plain.act(o), Action::stop);
}

TEST(StopCheck, DisabledTheNavigatorsStopIsTheAgents) {
  RoomNavAgent agent(std::make_unique<FixedMapper>(uniform_maps(0.0f)),
                     std::make_unique<RecordingPredictor>(), std::make_unique<StoppingNavigator>());
  Observation o;
  agent.reset(o);
  EXPECT_EQ(agent.act(o), Action::stop);
}

// Records the steps at which it is asked for a point.
struct StepRecordingPredictor : PointPredictor {
  std::vector<int> steps;
  Eigen::Vector2d predict(const Observation& o, const BeliefMaps*) override {
    steps.push_back(o.step);
    return o.gps + Eigen::Vector2d(steps.size() % 2 ? 5 : -5, 0);  // two rooms in turn
  }
};
struct TurningNavigator : Navigator {
  void reset() override {}
  Action act(const Observation&, const Eigen::Vector2d&) override { return Action::turn_left; }
};

// The steps, of 0-100, at which an agent that moves `per_step` metres a step is asked for a
// point, on a schedule of every 6 steps that holds the point for 30 steps after 24 on one
// spot (or never, with `hold_steps` 0).
std::vector<int> prediction_steps(double per_step, int hold_steps) {
  PointSchedule schedule{6, 500};
  schedule.hold_steps = hold_steps;
  schedule.stuck_steps = 24;
  auto predictor = std::make_unique<StepRecordingPredictor>();
  StepRecordingPredictor* recorder = predictor.get();
  RoomNavAgent agent(std::make_unique<FixedMapper>(uniform_maps(0)), std::move(predictor),
                     std::make_unique<TurningNavigator>(), schedule);
  Observation o;
  agent.reset(o);
  for (int t = 0; t <= 100; ++t) {
    o.step = t;
    o.gps = {per_step * t, 0};
    agent.act(o);
  }
  return recorder->steps;
}

TEST(PointSchedule, AnAgentStuckOnOneSpotHoldsItsPointAndThenPredictsAgain) {
  std::vector<int> every_six;
  for (int t = 0; t <= 100; t += 6) every_six.push_back(t);
  // Turning on the spot: four points, a hold over steps 24-53, four more from step 54 (the
  // steps held count towards no window), a hold from 78.
  EXPECT_EQ(prediction_steps(0, 30), (std::vector<int>{0, 6, 12, 18, 54, 60, 66, 72}));
  // Walking, or without holds, every sixth step.
  EXPECT_EQ(prediction_steps(0.25, 30), every_six);
  EXPECT_EQ(prediction_steps(0, 0), every_six);
  // Creeping 2 cm a step stays within the 0.5 m radius over 24 steps, and is held.
  EXPECT_EQ(prediction_steps(0.02, 30), (std::vector<int>{0, 6, 12, 18, 54, 60, 66, 72}));
}

}  // namespace
}  // namespace unscene
