#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdlib>

#include "render/embree_renderer.h"
#include "render/gl_renderer.h"
#include "render/map_image.h"
#include "sim/env.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

const std::string kData = UNSCENE_TEST_DATA;

const House& golden_house() {
  static const auto house = House::build(load_house_plan(kData + "/golden_house.house.json"));
  return *house;
}

// The fixed pose of the golden images: in the kitchen, looking across the counter.
Pose golden_pose() { return Pose{Vec3(-2.931, 0.01, 2.537), 200 * M_PI / 180}; }

CameraSettings small_camera(int size = 128) {
  CameraSettings c;
  c.width = c.height = size;
  return c;
}

// Compares with a golden PNG (RGB); UNSCENE_UPDATE_GOLDEN=1 rewrites it instead.
void expect_matches_golden(const Image& image, const std::string& name) {
  const std::string path = kData + "/golden/" + name;
  if (std::getenv("UNSCENE_UPDATE_GOLDEN")) {
    write_png(image, path);
    return;
  }
  cv::Mat golden = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(golden.empty()) << path;
  ASSERT_EQ(golden.cols, image.width);
  ASSERT_EQ(golden.rows, image.height);
  double total = 0;
  int far_off = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const cv::Vec3b bgr = golden.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        const int d = std::abs(int(image.rgb[3 * (y * image.width + x) + c]) - int(bgr[2 - c]));
        total += d;
        far_off += d > 24;
      }
    }
  const double pixels = 3.0 * image.width * image.height;
  // Tolerance for a different Mesa or Embree build: small mean error, few outliers.
  EXPECT_LT(total / pixels, 2.0) << name;
  EXPECT_LT(far_off / pixels, 0.01) << name;
  if (total / pixels >= 2.0 || far_off / pixels >= 0.01)
    write_png(image, std::filesystem::path(testing::scratch_dir("golden-diff")) / name);
}

TEST(Sensors, GoldenImagesForBothBackEnds) {
  Frame frame;
  GlRenderer gl(golden_house().scene, small_camera());
  gl.render(golden_pose(), frame);
  expect_matches_golden(rgb_image(frame), "gl_rgb.png");
  expect_matches_golden(depth_image(frame), "gl_depth.png");
  EmbreeRenderer embree(golden_house().scene, small_camera());
  embree.render(golden_pose(), frame);
  expect_matches_golden(rgb_image(frame), "embree_rgb.png");
  expect_matches_golden(depth_image(frame), "embree_depth.png");
}

TEST(Sensors, BackEndsAgreeOnDepthOverManyPoses) {
  for (int h = 0; h < 2; ++h) {
    const auto house = House::build(generate_house(Split::val, 13, h));
    GlRenderer gl(house->scene, small_camera(96));
    EmbreeRenderer embree(house->scene, small_camera(96));
    Rng rng(h);
    Frame a, b;
    for (int i = 0; i < 25; ++i) {
      const Pose pose{house->navmesh.random_point(rng), rng.uniform(-M_PI, M_PI)};
      gl.render(pose, a);
      embree.render(pose, b);
      int agree = 0;
      for (size_t p = 0; p < a.depth.size(); ++p)
        agree += std::abs(a.depth[p] - b.depth[p]) <= 0.01 * std::max(b.depth[p], 1e-3f);
      EXPECT_GE(agree, 0.99 * static_cast<double>(a.depth.size()))
          << "house " << h << " pose " << i;
    }
  }
}

TEST(Sensors, DepthIsZDepthClippedAndNormalised) {
  // In the two-room fixture's bedroom, facing the x = 8 wall (inner face at x = 7.9) from x = 5.9.
  const Scene scene = build_scene(testing::two_room_plan());
  EmbreeRenderer embree(scene, small_camera(64));
  GlRenderer gl(scene, small_camera(64));
  const Pose pose{Vec3(5.9, 0, 2.0), -M_PI / 2};  // facing +X
  Frame e, g;
  embree.render(pose, e);
  gl.render(pose, g);
  const size_t centre = 32 * 64 + 32;
  EXPECT_NEAR(e.depth[centre] * 10, 2.0, 0.01);
  EXPECT_NEAR(g.depth[centre] * 10, 2.0, 0.01);
  // z-depth: the same wall reads the same depth towards the image's side.
  EXPECT_NEAR(e.depth[32 * 64 + 5] * 10, 2.0, 0.01);
}

TEST(Sensors, BadCamerasAreRefused) {
  const Scene scene = build_scene(testing::two_room_plan());
  CameraSettings zero = small_camera(0), huge = small_camera(5000);
  EXPECT_THROW(EmbreeRenderer(scene, zero), Error);
  EXPECT_THROW(GlRenderer(scene, huge), Error);
  EXPECT_THROW(make_renderer("vulkan", scene, small_camera()), Error);
}

TEST(Sensors, EnvFillsObservationsThroughTheSensorsInterface) {
  const auto house = House::build(testing::two_room_plan());
  RendererSensors sensors(make_renderer("embree", house->scene, small_camera(32)));
  Env env(*house, &sensors);
  Episode e;
  e.episode_id = "0";
  e.scene_id = house->plan().id;
  e.start_position = Vec3(2, 0, 2);
  e.target = RoomType::bedroom;
  e.goals = {{Vec3(4.5, 0, 1), kSuccessMargin, 1, RoomType::bedroom}};
  e.geodesic_distance = 3;
  e.aim_position = Vec3(5, 0, 1);
  const Observation o = env.reset(e);
  EXPECT_EQ(o.width, 32);
  EXPECT_EQ(o.rgb.size(), 32u * 32 * 3);
  EXPECT_EQ(o.depth.size(), 32u * 32);
}

}  // namespace
}  // namespace unscene
