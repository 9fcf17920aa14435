#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "render/plan_image.h"
#include "render/room_palette.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

TEST(PlanImage, RoomsAreTintedByTypeWhereTheyLie) {
  const std::filesystem::path dir = std::filesystem::path(UNSCENE_TEST_TMP) / "plan_image";
  make_directories(dir);
  const auto path = dir / "two_rooms.png";
  write_plan_image(testing::two_room_plan(), path, 40);
  const cv::Mat image = cv::imread(path.string());
  ASSERT_FALSE(image.empty());
  // 0.5 m margin around an 8 x 4 m footprint, 40 px per metre.
  EXPECT_EQ(image.cols, 360);
  EXPECT_EQ(image.rows, 200);
  auto colour_at = [&](double x, double z) {
    const cv::Vec3b bgr =
        image.at<cv::Vec3b>(static_cast<int>((z + 0.5) * 40), static_cast<int>((x + 0.5) * 40));
    return std::array<int, 3>{bgr[2], bgr[1], bgr[0]};
  };
  const Rgb8 living = room_color(RoomType::living_room), bedroom = room_color(RoomType::bedroom);
  EXPECT_EQ(colour_at(2, 3), (std::array<int, 3>{living.r, living.g, living.b}));
  EXPECT_EQ(colour_at(6, 3), (std::array<int, 3>{bedroom.r, bedroom.g, bedroom.b}));
  EXPECT_EQ(colour_at(-0.3, 2), (std::array<int, 3>{255, 255, 255}));
}

}  // namespace
}  // namespace unscene
