#include <gtest/gtest.h>

#include "sim/env.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

class EnvTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { house_ = House::build(testing::three_room_plan()).release(); }
  static void TearDownTestSuite() { delete house_; }

  // Target: bedroom; start in the middle of the living room facing -X (the left bedroom).
  static Episode bedroom_episode() {
    Episode e;
    e.episode_id = "hand";
    e.scene_id = house_->plan().id;
    e.start_position = Vec3(10, 0, 2);
    e.start_yaw = M_PI / 2;
    e.target = RoomType::bedroom;
    e.goals = {{Vec3(3.8, 0, 2), kSuccessMargin, 0, RoomType::bedroom},
               {Vec3(16.2, 0, 2), kSuccessMargin, 2, RoomType::bedroom}};
    e.geodesic_distance = 6.2;
    e.aim_position = Vec3(3.5, 0, 2);
    return e;
  }

  static House* house_;
};
House* EnvTest::house_ = nullptr;

TEST_F(EnvTest, SuccessNeedsStopInsideTheShrunkRegion) {
  const Episode e = bedroom_episode();
  {
    Env env(*house_);
    env.reset(e);
    for (int i = 0; i < 24; ++i) env.step(Action::move_forward);  // x = 4.0: in the doorway
    env.step(Action::stop);
    const EpisodeMetrics m = env.metrics();
    EXPECT_FALSE(m.success);
    EXPECT_EQ(m.outcome, Outcome::near_target);
    EXPECT_EQ(m.spl, 0);
  }
  {
    Env env(*house_);
    env.reset(e);
    for (int i = 0; i < 25; ++i) env.step(Action::move_forward);  // x = 3.75: 0.25 m inside
    env.step(Action::stop);
    ASSERT_TRUE(env.done());
    const EpisodeMetrics m = env.metrics();
    EXPECT_TRUE(m.success);
    EXPECT_EQ(m.outcome, Outcome::success);
    EXPECT_NEAR(m.path_length, 6.25, 1e-3);
    EXPECT_NEAR(m.spl, 6.2 / 6.25, 1e-3);
    EXPECT_EQ(m.stopped_in, RoomType::bedroom);
    EXPECT_EQ(m.steps, 26);
    EXPECT_EQ(m.final_distance, 0);
  }
  {
    // Inside the region when the action budget runs out, without STOP: no success.
    Env env(*house_, nullptr, EnvSettings{30, {}});
    env.reset(e);
    while (!env.done()) env.step(Action::move_forward);
    const EpisodeMetrics m = env.metrics();
    EXPECT_EQ(m.steps, 30);
    EXPECT_FALSE(m.success);
    EXPECT_FALSE(m.called_stop);
    EXPECT_NE(m.outcome, Outcome::success);
  }
}

TEST_F(EnvTest, StoppingInTheWrongPlaceIsCategorised) {
  Episode e = bedroom_episode();
  Env env(*house_);
  env.reset(e);
  env.step(Action::stop);  // still in the middle of the living room
  EXPECT_EQ(env.metrics().outcome, Outcome::wrong_room);
  EXPECT_NEAR(env.metrics().final_distance, 6.2, 0.15);
}

TEST_F(EnvTest, GpsAndCompassAreRelativeToTheStart) {
  Env env(*house_);
  Observation o = env.reset(bedroom_episode());
  EXPECT_EQ(o.gps, Eigen::Vector2d::Zero());
  EXPECT_EQ(o.target, RoomType::bedroom);
  for (int i = 0; i < 4; ++i) o = env.step(Action::move_forward);
  EXPECT_NEAR(o.gps.x(), 1.0, 1e-3);  // forward
  EXPECT_NEAR(o.gps.y(), 0.0, 1e-3);
  for (int i = 0; i < 9; ++i) o = env.step(Action::turn_right);
  EXPECT_NEAR(o.compass, -M_PI / 2, 1e-9);
  for (int i = 0; i < 2; ++i) o = env.step(Action::move_forward);
  EXPECT_NEAR(o.gps.x(), 1.0, 1e-3);
  EXPECT_NEAR(o.gps.y(), 0.5, 1e-3);  // to the right of the start
  EXPECT_EQ(o.previous_action, Action::move_forward);
  EXPECT_EQ(o.step, 15);
}

TEST(Metrics, SplOnHandMadeTrajectoriesCountsSliding) {
  auto at = [](double x, double z) { return Pose{Vec3(x, 0, z), 0}; };
  // Two full steps, then a slide along a wall that moves only 0.1 m, then STOP.
  std::vector<TrajectoryStep> t = {{0, at(0, 0), std::nullopt, false},
                                   {1, at(0, -0.25), Action::move_forward, false},
                                   {2, at(0, -0.5), Action::move_forward, false},
                                   {3, at(0.1, -0.5), Action::move_forward, true},
                                   {4, at(0.1, -0.5), Action::stop, false}};
  const EpisodeMetrics m = compute_metrics(t, 0.55, true, 0, RoomType::kitchen);
  EXPECT_NEAR(m.path_length, 0.6, 1e-9);
  EXPECT_EQ(m.collisions, 1);
  EXPECT_NEAR(m.spl, 0.55 / 0.6, 1e-9);
  // A shorter path than l (the region is entered before P_GT) caps SPL at 1.
  EXPECT_NEAR(compute_metrics(t, 0.8, true, 0, RoomType::kitchen).spl, 1.0, 1e-12);
  // Success needs STOP: the same trajectory without it scores nothing.
  t.pop_back();
  EXPECT_EQ(compute_metrics(t, 0.55, true, 0, RoomType::kitchen).spl, 0);
  EXPECT_EQ(room_nav_spl(false, 3, 2), 0);
}

TEST(Metrics, StuckAndTimeout) {
  std::vector<TrajectoryStep> t = {{0, {Vec3::Zero(), 0}, std::nullopt, false}};
  for (int i = 1; i <= 30; ++i)
    t.push_back({i, {Vec3(0, 0, -0.01 * i), 0}, Action::move_forward, true});
  EXPECT_EQ(compute_metrics(t, 5, false, 5, std::nullopt).outcome, Outcome::stuck);
  for (int i = 31; i <= 60; ++i)
    t.push_back({i, {Vec3(0, 0, -0.25 * i), 0}, Action::move_forward, false});
  EXPECT_EQ(compute_metrics(t, 5, false, 5, std::nullopt).outcome, Outcome::timeout);
}

}  // namespace
}  // namespace unscene
