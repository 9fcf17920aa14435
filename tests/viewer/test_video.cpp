// Records, the composer and the video writer.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <map>

#include "agent/mapper.h"
#include "sim/error.h"
#include "sim/io.h"
#include "sim/random.h"
#include "tests/sim/fixtures.h"
#include "tests/viewer/helpers.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/composer.h"
#include "viewer/video/rasterizer.h"
#include "viewer/video/render_episode.h"
#include "viewer/video/video_writer.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

// One oracle episode in the golden house, run once per test process with --video --frames.
class VideoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing::scratch_dir("video"));
    const fs::path houses = testing::golden_house_with_episodes(*root_, 2, 3);
    houses_ = new HouseSet(houses);
    RunConfig c;
    c.houses = houses;
    c.episodes = *root_ / "episodes.json.gz";
    c.out = *root_ / "run";
    c.agent.preset = "shortest-path";
    c.video = true;
    c.video_options.frames = true;
    c.progress = false;
    run_episodes(c);
  }
  static void TearDownTestSuite() {
    delete houses_;
    delete root_;
  }
  static fs::path episode_dir() { return *root_ / "run" / "episodes" / "0"; }
  static fs::path* root_;
  static HouseSet* houses_;
};
fs::path* VideoTest::root_ = nullptr;
HouseSet* VideoTest::houses_ = nullptr;

TEST_F(VideoTest, Mp4IsH264Yuv420pWithOneFramePerStepPlusTheFinalFrame) {
  const EpisodeRecord record = load_record(episode_dir());
  const VideoInfo info = probe_video(episode_dir() / "video.mp4");
  EXPECT_EQ(info.codec, "h264");
  EXPECT_EQ(info.pixel_format, "yuv420p");
  Composer composer(houses_->get(record.episode.scene_id), record);
  EXPECT_EQ(info.width, composer.width());
  EXPECT_EQ(info.height, composer.height());
  EXPECT_EQ(info.width % 2, 0);
  EXPECT_EQ(info.height % 2, 0);
  EXPECT_EQ(info.frames, static_cast<int>(record.steps.size()) + 1);
}

TEST_F(VideoTest, ATruncatedCopyStillDecodesUpToItsLastFragment) {
  const std::string bytes = read_file(episode_dir() / "video.mp4");
  const fs::path cut = *root_ / "cut.mp4";
  write_file_atomic(cut, bytes.substr(0, bytes.size() * 6 / 10));
  const VideoInfo whole = probe_video(episode_dir() / "video.mp4");
  const VideoInfo part = probe_video(cut);
  EXPECT_EQ(part.codec, "h264");
  EXPECT_GE(part.frames, 10);  // at least one whole one-second fragment
  EXPECT_LT(part.frames, whole.frames);
}

// The web viewer reads a record only through its checked reader: nothing is opened by name.
TEST_F(VideoTest, ARecordLoadsThroughItsReaderAlone) {
  std::map<std::string, std::string> files;
  for (const char* name : {"episode.json", "steps.jsonl"})
    files[name] = read_file(episode_dir() / name);
  std::vector<std::string> asked;
  auto reader = [&](const fs::path& path) -> std::optional<std::string> {
    asked.push_back(path.filename().string());
    const auto it = files.find(path.filename().string());
    if (it == files.end()) return std::nullopt;
    return it->second;
  };
  const fs::path nowhere = *root_ / "no-such-directory";
  const EpisodeRecord through = load_record(nowhere, reader);
  const EpisodeRecord direct = load_record(episode_dir());
  EXPECT_EQ(asked, (std::vector<std::string>{"episode.json", "steps.jsonl", "beliefs.bin"}));
  EXPECT_EQ(through.steps.size(), direct.steps.size());
  EXPECT_EQ(through.episode.episode_id, direct.episode.episode_id);
  EXPECT_TRUE(through.beliefs.empty());
  files.erase("steps.jsonl");
  try {
    load_record(nowhere, reader);
    FAIL() << "a record without steps.jsonl loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((nowhere / "steps.jsonl").string()), std::string::npos)
        << e.what();
  }
}

TEST_F(VideoTest, AFrameRenderedAgainFromTheRecordEqualsTheFrameOfTheRun) {
  const EpisodeRecord record = load_record(episode_dir());
  VideoOptions options;
  options.frames = true;
  const fs::path again = *root_ / "again";
  const int frames =
      render_episode(*root_ / "run", "0", options, &houses_->get(record.episode.scene_id), again);
  EXPECT_EQ(frames, static_cast<int>(record.steps.size()) + 1);
  for (const char* name : {"frame_0000.png", "frame_0005.png"})
    EXPECT_EQ(read_file(again / name), read_file(episode_dir() / name)) << name;
}

TEST_F(VideoTest, GoldenComposedFrame) {
  const EpisodeRecord record = load_record(episode_dir());
  Composer composer(houses_->get(record.episode.scene_id), record);
  Rasterizer rasterizer;
  const Image frame = rasterizer.draw(composer.describe(5));
  const std::string golden = std::string(UNSCENE_TEST_DATA) + "/golden/frame.png";
  if (std::getenv("UNSCENE_UPDATE_GOLDEN")) {
    write_png(frame, golden);
    return;
  }
  const cv::Mat expected = cv::imread(golden, cv::IMREAD_COLOR);
  ASSERT_EQ(expected.cols, frame.width);
  ASSERT_EQ(expected.rows, frame.height);
  double total = 0;
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x)
      for (int c = 0; c < 3; ++c)
        total += std::abs(int(frame.rgb[3 * (y * frame.width + x) + c]) -
                          int(expected.at<cv::Vec3b>(y, x)[2 - c]));
  EXPECT_LT(total / (3.0 * frame.width * frame.height), 1.5);
}

TEST_F(VideoTest, DescriptionPlacesMarkersAndMarksCollisions) {
  EpisodeRecord record = load_record(episode_dir());
  record.steps[3].collided = true;
  Composer composer(houses_->get(record.episode.scene_id), record);
  const FrameDescription f = composer.describe(3);
  const Marker* goal = f.marker("goal");
  const Marker* agent = f.marker("agent");
  const Marker* start = f.marker("start");
  ASSERT_TRUE(goal && agent && start);
  // The map panel spans x in [316, 716): all three markers lie on it.
  for (const Marker* m : {goal, agent, start}) {
    EXPECT_GT(m->at.x(), 316);
    EXPECT_LT(m->at.x(), 716);
  }
  EXPECT_EQ(goal->color.r, 200);
  ASSERT_TRUE(f.marker("predicted"));
  EXPECT_EQ(f.marker("predicted")->color.g, 200);
  auto has_red_border = [](const FrameDescription& d) {
    return std::any_of(d.rectangles.begin(), d.rectangles.end(), [&](const RectangleShape& r) {
      return r.color.r == 220 && r.alpha < 1 && r.box.width == d.width;
    });
  };
  EXPECT_TRUE(has_red_border(f));
  EXPECT_FALSE(has_red_border(composer.describe(2)));
  // The final frame carries the metrics.
  const FrameDescription last = composer.describe(composer.frame_count() - 1);
  EXPECT_TRUE(std::any_of(last.labels.begin(), last.labels.end(),
                          [](const Label& l) { return l.text == "SUCCESS"; }));
  // Scale 2 doubles the canvas and keeps it even.
  Composer big(houses_->get(record.episode.scene_id), record, ComposerSettings{2, 1});
  EXPECT_EQ(big.width(), 2 * composer.width());
  EXPECT_EQ(big.height() % 2, 0);
}

// The fog of war is kept as the cells each step sees first: a composer asked for frames in
// any order (a user scrubbing back and forth) draws each exactly as one asked in sequence.
TEST_F(VideoTest, FramesInAnyOrderEqualFramesInSequence) {
  const EpisodeRecord record = load_record(episode_dir());
  const House& house = houses_->get(record.episode.scene_id);
  auto maps_of = [](const FrameDescription& f) {
    std::vector<std::vector<uint8_t>> maps;
    for (const auto& image : f.images)
      if (image.name == "map" || image.name == "ego") maps.push_back(image.image.rgb);
    return maps;
  };
  Composer in_sequence(house, record);
  std::vector<std::vector<std::vector<uint8_t>>> expected;
  for (int k = 0; k < in_sequence.frame_count(); ++k)
    expected.push_back(maps_of(in_sequence.describe(k)));
  ASSERT_GT(expected.size(), 6u);
  EXPECT_NE(expected.front(), expected[expected.size() - 2]) << "the fog never lifted";

  Composer scrubbed(house, record);
  Rng rng(11);
  std::vector<int> order;
  for (int k = 0; k < 3 * scrubbed.frame_count(); ++k)
    order.push_back(rng.uniform_int(0, scrubbed.frame_count() - 1));
  order.push_back(scrubbed.frame_count() - 1);
  order.push_back(0);
  for (int k : order) EXPECT_EQ(maps_of(scrubbed.describe(k)), expected[k]) << "frame " << k;
}

// Each map panel and the crops carry a scale bar of a round length, drawn to their scale: the
// egocentric map spans 10 m, a crop 26 m, and the allocentric map's scale is what separates
// the start and goal markers.
TEST_F(VideoTest, ScaleBarsMeasureTheirPanels) {
  const EpisodeRecord record = load_record(episode_dir());
  Composer composer(houses_->get(record.episode.scene_id), record);
  const FrameDescription f = composer.describe(3);
  auto same = [](const Box& a, const Box& b) {
    return a.x == b.x && a.y == b.y && a.width == b.width && a.height == b.height;
  };
  // Pixels per metre of the bar in `panel`, from its length and its label.
  auto bar_scale = [&](const Box& panel) {
    for (const Polyline& line : f.lines) {
      if (!same(line.clip, panel) || line.points.size() != 4) continue;
      const double length = line.points[2].x() - line.points[1].x();
      for (const Label& label : f.labels)
        if (std::abs(label.at.x() - (line.points[2].x() + 4)) < 1e-9 && label.text.size() > 2 &&
            label.text.compare(label.text.size() - 2, 2, " m") == 0) {
          const double metres = std::stod(label.text);
          EXPECT_TRUE(metres == 1 || metres == 2 || metres == 5 || metres == 10) << label.text;
          EXPECT_LE(length, panel.width / 5.0 + 1e-9);
          return length / metres;
        }
    }
    ADD_FAILURE() << "no scale bar in the panel at x " << panel.x;
    return 0.0;
  };
  const Box ego = f.marker("ego_agent")->clip, map = f.marker("agent")->clip,
            crop = f.marker("crop_agent")->clip;
  EXPECT_NEAR(bar_scale(ego), ego.width / 10.0, 1e-9);
  EXPECT_NEAR(bar_scale(crop), crop.width / 26.0, 1e-9);
  const Vec3 start = record.episode.start_pose().position, goal = record.episode.goal_position();
  const double map_ppm = (f.marker("goal")->at - f.marker("start")->at).norm() /
                         std::hypot(goal.x() - start.x(), goal.z() - start.z());
  EXPECT_NEAR(bar_scale(map), map_ppm, 1e-6 * map_ppm);
}

// Row 3 shows the maps the agent made at the pose rows 1 and 2 show. The record keeps an
// agent's maps with the step they led to (they describe the pose before it), so with the
// ground-truth mapper's maps, recorded as run_episode records them, rows 2 and 3 of every
// frame are the same picture.
TEST_F(VideoTest, RowsTwoAndThreeShowOnePoseWithGroundTruthMaps) {
  EpisodeRecord record = load_record(episode_dir());
  const House& house = houses_->get(record.episode.scene_id);
  const int cells = EgoCropSettings{}.cells;
  record.beliefs.clear();
  for (size_t k = 0; k < record.steps.size(); ++k) {
    const Pose& made_at = record.steps[k == 0 ? 0 : k - 1].pose;
    record.beliefs.push_back(one_hot_beliefs(ego_crops(house.topdown, made_at), cells));
  }
  ASSERT_EQ(record.steps.back().action, Action::stop);
  Composer composer(house, record);
  for (int frame = 0; frame < composer.frame_count(); ++frame) {
    const FrameDescription f = composer.describe(frame);
    for (int t = 0; t < kNumTargetTypes; ++t) {
      const std::string type(name_of(static_cast<RoomType>(t)));
      const ImageLayer* truth = nullptr;
      const ImageLayer* belief = nullptr;
      for (const ImageLayer& layer : f.images) {
        if (layer.name == "truth_" + type) truth = &layer;
        if (layer.name == "belief_" + type) belief = &layer;
      }
      ASSERT_TRUE(truth && belief) << "frame " << frame;
      EXPECT_EQ(belief->image.rgb, truth->image.rgb) << "frame " << frame << ", " << type;
    }
  }
}

TEST(VideoWriter, FailuresLeaveNothingUnderTheFinalName) {
  Image frame;
  frame.width = 64, frame.height = 48;
  frame.rgb.assign(64 * 48 * 3, 128);
  EXPECT_THROW(VideoWriter("/proc/no-such-dir/video.mp4", 64, 48), Error);
  EXPECT_THROW(VideoWriter(fs::path(testing::scratch_dir("odd")) / "v.mp4", 63, 48), Error);
  const fs::path dir = testing::scratch_dir("abandoned");
  {
    VideoWriter writer(dir / "video.mp4", 64, 48);
    writer.write(frame);
    Image wrong = frame;
    wrong.width = 32;
    EXPECT_THROW(writer.write(wrong), Error);
  }  // abandoned without close()
  EXPECT_TRUE(fs::is_empty(dir));
  {
    VideoWriter writer(dir / "video.mp4", 64, 48);
    for (int i = 0; i < 25; ++i) writer.write(frame);
    writer.close();
  }
  EXPECT_EQ(probe_video(dir / "video.mp4").frames, 25);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
}

// Translucent rectangles are blended where they draw only (a box; an outline's four strips),
// not by blending a copy of the whole canvas: the pixels must be those of the whole-canvas
// blend, for a filled box, an outline, a frame-wide border and one that leaves the canvas.
TEST(Rasterizer, TranslucentRectanglesEqualAWholeCanvasBlend) {
  FrameDescription f;
  f.width = 320, f.height = 240;
  f.background = {250, 250, 250};
  ImageLayer layer;
  layer.image.width = layer.image.height = 16;
  Rng rng(5);
  for (int i = 0; i < 16 * 16 * 3; ++i)
    layer.image.rgb.push_back(static_cast<uint8_t>(rng.uniform_int(0, 255)));
  layer.area = {10, 10, 300, 220};
  f.images.push_back(layer);
  f.rectangles = {{{40, 30, 90, 50}, {255, 255, 255}, 0, 0.75f},
                  {{150, 60, 120, 100}, {0, 90, 200}, 3, 0.5f},
                  {{0, 0, 320, 240}, {220, 0, 0}, 8, 0.6f},
                  {{290, 200, 80, 80}, {20, 200, 20}, 0, 0.3f},
                  {{100, 120, 60, 60}, {90, 90, 90}, 2, 1.0f}};
  Rasterizer rasterizer;
  const Image drawn = rasterizer.draw(f);

  FrameDescription under = f;
  under.rectangles.clear();
  Image expected = rasterizer.draw(under);
  cv::Mat canvas(f.height, f.width, CV_8UC3, expected.rgb.data());
  for (const RectangleShape& r : f.rectangles) {
    const cv::Rect box(r.box.x, r.box.y, r.box.width, r.box.height);
    const cv::Scalar color(r.color.r, r.color.g, r.color.b);
    const int thickness = r.line_width > 0 ? r.line_width : cv::FILLED;
    if (r.alpha >= 1) {
      cv::rectangle(canvas, box, color, thickness);
      continue;
    }
    cv::Mat overlay = canvas.clone();
    cv::rectangle(overlay, box, color, thickness);
    cv::addWeighted(overlay, r.alpha, canvas, 1 - r.alpha, 0, canvas);
  }
  ASSERT_EQ(drawn.rgb.size(), expected.rgb.size());
  EXPECT_TRUE(drawn.rgb == expected.rgb);
  EXPECT_LT(drawn.rgb[3 * (2 * 320 + 160) + 1], 150) << "the border was not drawn";
}

// The render loop draws each frame into one the encoder is done with: a spent buffer of
// another frame's pixels gives the same frame as a fresh one, and the writer hands spent
// frames back with the video's size, encoding in the background or not.
TEST_F(VideoTest, AFrameDrawnIntoASpentBufferEqualsAFreshOne) {
  EpisodeRecord record = load_record(episode_dir());
  record.steps[2].collided = true;
  Composer composer(houses_->get(record.episode.scene_id), record);
  Rasterizer rasterizer;
  const fs::path dir = testing::scratch_dir("spare");
  for (bool background : {true, false}) {
    VideoSettings settings;
    settings.background = background;
    VideoWriter video(dir / "video.mp4", composer.width(), composer.height(), settings);
    int reused = 0;
    for (int i = 0; i < composer.frame_count(); ++i) {
      Image frame = video.spare();
      if (!frame.rgb.empty()) {
        ++reused;
        EXPECT_EQ(frame.width, composer.width());
        EXPECT_EQ(frame.rgb.size(), 3u * composer.width() * composer.height());
      }
      rasterizer.draw(composer.describe(i), frame);
      EXPECT_TRUE(frame.rgb == rasterizer.draw(composer.describe(i)).rgb) << "frame " << i;
      video.write(std::move(frame));
    }
    video.close();
    EXPECT_GT(reused, 0) << (background ? "background" : "foreground");
    EXPECT_EQ(probe_video(dir / "video.mp4").frames, composer.frame_count());
  }
}

TEST(Beliefs, QuantisedCompressedAndSmallEnough) {
  std::vector<std::optional<BeliefMaps>> steps;
  Rng rng(1);
  for (int t = 0; t < 500; ++t) {
    BeliefMaps b(64);
    for (int type = 0; type < kNumTargetTypes; ++type)
      for (int row = 0; row < 64; ++row)
        for (int col = 0; col < 64; ++col) {
          // Smooth blobs, as a decoder of transposed convolutions makes, plus noise.
          const double d = std::hypot(row - 20 - type * 5 - t % 7, col - 30);
          const float inside = static_cast<float>(std::exp(-d * d / 200.0));
          const float target = static_cast<float>(
              std::clamp(0.5 * std::exp(-d * d / 60.0) + 0.02 * rng.uniform(), 0.0, 1.0));
          b.at(type, 2, row, col) = target;
          b.at(type, 1, row, col) = std::max(0.0f, inside - target);
          b.at(type, 0, row, col) = 1 - b.at(type, 1, row, col) - b.at(type, 2, row, col);
        }
    steps.push_back(std::move(b));
  }
  steps[3].reset();  // a step without maps
  const std::string bytes = encode_beliefs(steps);
  EXPECT_LT(bytes.size(), 5u * 1024 * 1024) << bytes.size();
  const auto back = decode_beliefs(bytes, "beliefs.bin");
  ASSERT_EQ(back.size(), steps.size());
  EXPECT_FALSE(back[3].has_value());
  for (int klass = 0; klass < 3; ++klass)
    EXPECT_NEAR(back[10]->at(2, klass, 25, 30), steps[10]->at(2, klass, 25, 30), 2.01 / 63);
  EXPECT_THROW(decode_beliefs(bytes.substr(0, bytes.size() / 2), "beliefs.bin"), Error);
}

}  // namespace
}  // namespace unscene
