#include <gtest/gtest.h>

#include "agent/point_memory.h"
#include "agent/room_nav_agent.h"
#include "sim/episode_frame.h"

namespace unscene {
namespace {

constexpr int kCells = 64;
constexpr double kCropM = 26, kCell = kCropM / kCells;

// A heatmap over the crop seen from gps/compass, with `mass` at the crop cells under each
// place (episode frame) and nothing elsewhere.
std::vector<float> heatmap_at(const std::vector<std::pair<Eigen::Vector2d, float>>& places,
                              const Eigen::Vector2d& gps, double compass) {
  std::vector<float> h(kCells * kCells, 0.0f);
  for (const auto& [place, mass] : places) {
    const Eigen::Vector2d ahead_right = to_agent_frame(gps, compass, place);
    const int row = static_cast<int>(std::lround(31.5 - ahead_right.x() / kCell));
    const int col = static_cast<int>(std::lround(31.5 + ahead_right.y() / kCell));
    h[row * kCells + col] += mass;
  }
  return h;
}

PointMemory memory(double keep) { return PointMemory(keep, kCell, 40); }

// The memory's point is where the heatmap puts its mass, in the episode frame, from any pose.
TEST(PointMemory, FindsTheHeatmapsPlaceFromAnyPose) {
  const Eigen::Vector2d place(3.2, -4.1);
  for (const double compass : {0.0, 0.7, 2.0, -2.6}) {
    const Eigen::Vector2d gps(1.0, 0.5);
    PointMemory m = memory(0.7);
    const Eigen::Vector2d point =
        m.add(heatmap_at({{place, 1.0f}}, gps, compass), kCells, kCropM, gps, compass);
    EXPECT_LT((point - place).norm(), 1.5 * kCell) << compass;
  }
}

// Two places of nearly equal mass, the lead changing hands at every prediction: alone, each
// prediction jumps to the other place; with the memory, one prediction that favours the
// other place a little does not move the point from where several predictions put it.
TEST(PointMemory, OnePredictionDoesNotOutweighSeveral) {
  const Eigen::Vector2d p(2.0, 2.0), q(-3.0, 1.0), gps(0, 0);
  const auto favour = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return heatmap_at({{a, 0.55f}, {b, 0.45f}}, gps, 0.3);
  };
  PointMemory keeping = memory(0.7), forgetting = memory(0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((keeping.add(favour(p, q), kCells, kCropM, gps, 0.3) - p).norm(), 0.5);
    forgetting.add(favour(p, q), kCells, kCropM, gps, 0.3);
  }
  EXPECT_LT((keeping.add(favour(q, p), kCells, kCropM, gps, 0.3) - p).norm(), 0.5);
  EXPECT_LT((forgetting.add(favour(q, p), kCells, kCropM, gps, 0.3) - q).norm(), 0.5);
  // Evidence that keeps favouring the other place wins in the end.
  Eigen::Vector2d point = p;
  for (int i = 0; i < 10; ++i) point = keeping.add(favour(q, p), kCells, kCropM, gps, 0.3);
  EXPECT_LT((point - q).norm(), 0.5);
}

// A place the agent refused to stop at leaves the memory: the next point is the other place.
TEST(PointMemory, AForgottenPlaceLosesItsMass) {
  const Eigen::Vector2d p(2.0, 2.0), q(-3.0, 1.0), gps(0, 0);
  PointMemory m = memory(0.9);
  for (int i = 0; i < 5; ++i)
    m.add(heatmap_at({{p, 0.8f}, {q, 0.2f}}, gps, 0), kCells, kCropM, gps, 0);
  m.forget(p, 2.0);
  const Eigen::Vector2d point =
      m.add(heatmap_at({{p, 0.5f}, {q, 0.5f}}, gps, 0), kCells, kCropM, gps, 0);
  EXPECT_LT((point - q).norm(), 0.5);
}

// A predictor whose heatmaps favour p two times in three and q the third, by a little, as
// maps that change a little between predictions do; its points follow the lead.
struct WaveringPredictor : PointPredictor {
  Eigen::Vector2d p{2.0, 2.0}, q{-3.0, 1.0};
  int calls = 0;
  Eigen::Vector2d predict(const Observation&, const BeliefMaps*) override {
    return calls++ % 3 == 2 ? q : p;
  }
  std::optional<std::vector<float>> heatmap(const Observation& o, const BeliefMaps*) override {
    const bool favours_q = calls++ % 3 == 2;
    return heatmap_at({{p, favours_q ? 0.45f : 0.55f}, {q, favours_q ? 0.55f : 0.45f}}, o.gps,
                      o.compass);
  }
};
struct StillNavigator : Navigator {
  void reset() override {}
  Action act(const Observation&, const Eigen::Vector2d&) override { return Action::turn_left; }
};

TEST(PointMemory, TheAgentWithAMemoryKeepsItsPoint) {
  for (const double keep : {0.0, 0.7}) {
    PointSchedule schedule{6, 500, keep};
    RoomNavAgent agent(nullptr, std::make_unique<WaveringPredictor>(),
                       std::make_unique<StillNavigator>(), schedule);
    Observation o;
    agent.reset(o);
    int at_p = 0;
    for (int t = 0; t < 54; ++t) {
      o.step = t;
      agent.act(o);
      at_p += (*agent.debug().predicted_point - Eigen::Vector2d(2.0, 2.0)).norm() < 0.5;
    }
    if (keep > 0)
      EXPECT_EQ(at_p, 54);
    else
      EXPECT_EQ(at_p, 36);  // the predictions alone: at q for six steps in every eighteen
  }
}

}  // namespace
}  // namespace unscene
