#include <gtest/gtest.h>

#include "sim/house_generator.h"
#include "viewer/figures/room_priors.h"

namespace unscene {
namespace {

TEST(RoomPriors, KitchenPeaksBottomLeftAndDiningLiesNearerItThanBedrooms) {
  std::vector<HousePlan> plans;
  for (int i = 0; i < 60; ++i) plans.push_back(generate_house(Split::train, 3, i));
  const RoomPriors p = room_priors(plans, 32);
  ASSERT_GT(p.houses, 50);
  const Eigen::Vector2i kitchen = p.peak(RoomType::kitchen);
  EXPECT_LT(kitchen.x(), 16);   // left half
  EXPECT_GE(kitchen.y(), 16);   // bottom half
  const Eigen::Vector2d k = p.centroid(RoomType::kitchen);
  const double dining = (p.centroid(RoomType::dining_room) - k).norm();
  const double bedroom = (p.centroid(RoomType::bedroom) - k).norm();
  EXPECT_LT(dining, bedroom);
  for (const auto& d : p.density)
    for (float v : d) ASSERT_TRUE(v >= 0 && v <= 1);
}

}  // namespace
}  // namespace unscene
