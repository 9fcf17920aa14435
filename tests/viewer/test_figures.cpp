#include <gtest/gtest.h>

#include "sim/house_generator.h"
#include "viewer/figures/figures.h"
#include "viewer/figures/room_priors.h"

namespace unscene {
namespace {

TEST(RoomPriors, KitchenPeaksBottomLeftAndDiningLiesNearerItThanBedrooms) {
  std::vector<HousePlan> plans;
  for (int i = 0; i < 60; ++i) plans.push_back(generate_house(Split::train, 3, i));
  const RoomPriors p = room_priors(plans, 32);
  ASSERT_GT(p.houses, 50);
  const Eigen::Vector2i kitchen = p.peak(RoomType::kitchen);
  EXPECT_LT(kitchen.x(), 16);  // left half
  EXPECT_GE(kitchen.y(), 16);  // bottom half
  const Eigen::Vector2d k = p.centroid(RoomType::kitchen);
  const double dining = (p.centroid(RoomType::dining_room) - k).norm();
  const double bedroom = (p.centroid(RoomType::bedroom) - k).norm();
  EXPECT_LT(dining, bedroom);
  for (const auto& d : p.density)
    for (float v : d) ASSERT_TRUE(v >= 0 && v <= 1);
}

TEST(TrajectoriesFigure, RunsOfOnePresetAreToldApartInTheLegend) {
  const std::vector<std::string> presets = {"Ours", "Ours", "Oracle"};
  EXPECT_EQ(default_run_labels({"/tmp/ev-a/runs/ours-1a2b", "/tmp/ev-b/runs/ours-3c4d/",
                                "/tmp/ev-a/runs/oracle-5e6f"},
                               presets),
            (std::vector<std::string>{"Ours (ev-a)", "Ours (ev-b)", "Oracle"}));
  // Runs outside an eval go by their directory's name, and by their path where that is shared.
  EXPECT_EQ(default_run_labels({"x/run1", "y/run2", "z"}, presets),
            (std::vector<std::string>{"Ours (run1)", "Ours (run2)", "Oracle"}));
  EXPECT_EQ(default_run_labels({"x/run", "y/run", "z"}, presets),
            (std::vector<std::string>{"Ours (x/run)", "Ours (y/run)", "Oracle"}));
  EXPECT_EQ(default_run_labels({"a", "b"}, {"Ours", "Oracle"}),
            (std::vector<std::string>{"Ours", "Oracle"}));
}

}  // namespace
}  // namespace unscene
