// The anticipation mapper: its memory registers evidence where the ground truth is, the
// synthetic training views agree with rendered ones, and each learned part learns (it
// overfits a tiny set, and a small seeded run beats the prior on held-out houses).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <memory>

#include "agent/anticipation.h"
#include "agent/completion_data.h"
#include "agent/dataset.h"
#include "agent/evidence_map.h"
#include "agent/presets.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/house_generator.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

constexpr int kCells = 64;
constexpr size_t kPlane = kCells * kCells;

// A generated house, shared by the tests of this process.
const House& generated_house(Split split, int index) {
  static std::map<std::pair<int, int>, std::unique_ptr<House>> houses;
  auto& h = houses[{static_cast<int>(split), index}];
  if (!h) h = House::build(generate_house(split, 5, index));
  return *h;
}

// Agreement of the evidence's room classes with the true crops: of the cells whose
// evidence names a room class, the fraction where the truth has that class (a target type
// k: crop k says "room of type k"; another room: inside the house, no target type).
struct Agreement {
  double fraction = 0;
  size_t cells = 0;
};

Agreement agreement(const std::vector<float>& input,
                    const std::array<std::vector<uint8_t>, kNumTargetTypes>& crops) {
  size_t agree = 0, cells = 0;
  for (size_t at = 0; at < kPlane; ++at) {
    int best = -1;
    float best_value = 0;
    for (int k = 0; k < kNoRoomEvidence; ++k)
      if (input[(3 + k) * kPlane + at] > best_value)
        best = k, best_value = input[(3 + k) * kPlane + at];
    if (best < 0) continue;
    ++cells;
    if (best < kNumTargetTypes) {
      agree += crops[best][at] == kInsideTarget;
    } else {
      bool other = crops[0][at] != kOutsideHouse;
      for (int t = 0; t < kNumTargetTypes; ++t) other = other && crops[t][at] != kInsideTarget;
      agree += other;
    }
  }
  return {cells ? static_cast<double>(agree) / cells : 0, cells};
}

Episode first_episode(const House& house, const std::string& dir_name, uint64_t seed) {
  const std::string dir = testing::write_plans(dir_name, {house.plan()});
  const HouseSet set(dir);
  const auto episodes = generate_episodes(set, set.ids(), 1, seed);
  EXPECT_EQ(episodes.size(), 1u);
  return episodes.front();
}

TEST(EvidenceMap, RenderedViewsWithTrueLabelsLandWhereTheGroundTruthIs) {
  const House& house = generated_house(Split::val, 1);
  const Episode episode = first_episode(house, "anticipation-evidence", 3);
  CameraSettings camera;
  camera.width = camera.height = 128;
  RendererSensors sensors(make_renderer("embree", house.scene, camera));
  Env env(house, &sensors);
  Observation o = env.reset(episode);
  auto agent = make_agent({"shortest-path", "oracle"}, env.ground_truth(), 0);
  agent->reset(o);
  EvidenceMap evidence;
  double worst = 1;
  size_t steps = 0;
  while (!env.done()) {
    evidence.add_view(o.depth, o.width, o.height, true_evidence_labels(house, env.pose(), o), 64,
                      o.gps, o.compass);
    if (steps % 10 == 0) {
      const Agreement a =
          agreement(evidence.ego_input(o.gps, o.compass), env.ground_truth().ego_crops(env.pose()));
      EXPECT_GT(a.cells, 20u) << "step " << steps;
      worst = std::min(worst, a.fraction);
    }
    o = env.step(agent->act(o));
    ++steps;
  }
  EXPECT_GT(steps, 10u);
  // Cells straddle walls (26 m / 64 = 0.41 m), so a few disagree at room boundaries.
  EXPECT_GT(worst, 0.85);
}

TEST(SyntheticViews, NoiselessEvidenceAgreesWithTheGroundTruthAndCoversTheView) {
  const House& house = generated_house(Split::train, 2);
  SyntheticViewSettings s;
  s.room_mislabel = 0;
  s.point_noise = 0;
  s.trajectories_per_house = 3;
  s.samples_per_trajectory = 4;
  Rng rng(7);
  std::vector<CompletionSample> samples;
  synthesize_completion_samples(house, s, rng, samples);
  ASSERT_EQ(samples.size(), 12u);
  double agree = 0, cells = 0;
  for (const CompletionSample& sample : samples) {
    std::vector<float> input(sample.input.begin(), sample.input.end());
    for (float& v : input) v /= 255;
    const Agreement a = agreement(input, sample.crops);
    EXPECT_GE(a.cells, 5u);
    agree += a.fraction * a.cells;
    cells += a.cells;
    // Something is seen ahead of the agent (the top half of the crop), at the start too.
    size_t ahead = 0;
    for (int row = 0; row < kCells / 2; ++row)
      for (int col = 0; col < kCells; ++col)
        ahead += EvidenceMap::observed(input, kCells, row, col);
    EXPECT_GT(ahead, 5u);
  }
  // As for rendered views, only cells that straddle a wall disagree.
  EXPECT_GT(agree / cells, 0.9);
  EXPECT_GT(cells, 200);
}

TEST(SyntheticViews, AStraightWalkTakesQuarterMetreStepsAndTenDegreeTurns) {
  const std::vector<Vec3> path = {Vec3(0, 0, 0), Vec3(0, 0, -1), Vec3(1, 0, -1)};
  const std::vector<Pose> poses = walk_along(path, 0);
  // Ahead 1 m (4 steps), a right turn of 90 degrees (9 turns), 1 m to the right (4 steps).
  ASSERT_EQ(poses.size(), 1u + 4 + 9 + 4);
  EXPECT_NEAR(poses[4].position.z(), -1, 1e-9);
  EXPECT_NEAR(poses[13].yaw, -M_PI / 2, 1e-9);
  EXPECT_NEAR(poses.back().position.x(), 1, 1e-9);
}

// A few rendered views of one house with their true labels.
std::vector<SegmentationSample> rendered_views(const House& house, const std::string& dir,
                                               int every) {
  const Episode episode = first_episode(house, dir, 11);
  CameraSettings camera;
  camera.width = camera.height = 128;
  RendererSensors sensors(make_renderer("embree", house.scene, camera));
  return record_segmentation(house, episode, sensors, every);
}

// A segmentation model overfitted on a dozen views, trained once per test process.
struct TinySegmenter {
  std::string path;
  SegmentationMetrics train_metrics;
  SegmentationMetrics prior;
};

const TinySegmenter& tiny_segmenter() {
  static const TinySegmenter tiny = [] {
    std::vector<SegmentationSample> views =
        rendered_views(generated_house(Split::train, 3), "anticipation-seg-views", 3);
    views.resize(std::min<size_t>(views.size(), 12));
    SegmentationTrainSettings s;
    s.out = testing::scratch_dir("anticipation-seg") + "/seg.pt";
    s.width = 8;
    s.epochs = 120;
    s.batch = 12;
    s.learning_rate = 1e-2;
    s.threads = 1;
    s.mirror = false;  // what it must fit is these views, not their mirror images
    TinySegmenter t{s.out, train_segmentation(views, views, s),
                    evaluate_segmentation_prior(views, views)};
    return t;
  }();
  return tiny;
}

TEST(Segmentation, OverfitsADozenViews) {
  const TinySegmenter& tiny = tiny_segmenter();
  std::printf("segmentation overfit: pixel accuracy %.1f (majority %.1f)\n",
              tiny.train_metrics.pixel_accuracy, tiny.prior.pixel_accuracy);
  EXPECT_GT(tiny.train_metrics.pixel_accuracy, 90)
      << "majority class: " << tiny.prior.pixel_accuracy;
  EXPECT_LT(tiny.prior.pixel_accuracy, 80);
}

std::vector<CompletionSample> synthetic(Split split, int first, int houses, int trajectories,
                                        int samples) {
  SyntheticViewSettings s;
  s.trajectories_per_house = trajectories;
  s.samples_per_trajectory = samples;
  std::vector<CompletionSample> out;
  for (int i = first; i < first + houses; ++i) {
    Rng rng(static_cast<uint64_t>(100 + i));
    synthesize_completion_samples(generated_house(split, i), s, rng, out);
  }
  return out;
}

// Four rendered views of one house, every `every`-th step, and the settings of a small
// segmenter trained on them for one epoch: model files that only have to load.
std::vector<SegmentationSample> four_views(const std::string& dir, int every) {
  std::vector<SegmentationSample> views =
      rendered_views(generated_house(Split::train, 3), dir, every);
  views.resize(std::min<size_t>(views.size(), 4));
  return views;
}

SegmentationTrainSettings one_epoch_segmenter(const std::string& name) {
  SegmentationTrainSettings s;
  s.out = testing::scratch_dir("anticipation-" + name) + "/seg.pt";
  s.width = 8;
  s.epochs = 1;
  s.threads = 1;
  return s;
}

// A segmentation model file for the completion tests, which only bundle it.
const std::string& any_segmenter() {
  static const std::string path = [] {
    const std::vector<SegmentationSample> views = four_views("anticipation-any-seg-views", 8);
    const SegmentationTrainSettings s = one_epoch_segmenter("any-seg");
    train_segmentation(views, views, s);
    return s.out;
  }();
  return path;
}

CompletionTrainSettings tiny_completion(const std::string& name) {
  CompletionTrainSettings s;
  s.out = testing::scratch_dir("anticipation-" + name) + "/mapper.pt";
  s.segmenter = any_segmenter();
  s.width = 8;
  s.threads = 1;
  return s;
}

TEST(Completion, OverfitsEightSamples) {
  const std::vector<CompletionSample> samples = synthetic(Split::train, 0, 1, 2, 4);
  ASSERT_EQ(samples.size(), 8u);
  CompletionTrainSettings s = tiny_completion("overfit");
  s.epochs = 200;
  s.batch = 8;
  s.learning_rate = 1e-2;
  const EpochReport r = train_completion(samples, samples, s);
  std::printf("overfit: mIoU %.1f, room IoU %.1f\n", r.map.miou, r.map.class_iou[2]);
  EXPECT_GT(r.map.miou, 90);
  EXPECT_GT(r.map.class_iou[2], 80);
  // It knows the room under the agent, which the stop check asks, as well.
  std::printf("overfit: room here precision %.1f, recall %.1f\n", r.map.here_precision,
              r.map.here_recall);
  EXPECT_GT(r.map.here_precision, 90);
  EXPECT_GT(r.map.here_recall, 90);
  const MapMetrics file = evaluate_completion(s.out, samples);
  EXPECT_NEAR(file.miou, r.map.miou, 0.5);  // the file holds the model
  EXPECT_NEAR(file.here_recall, r.map.here_recall, 1);
}

TEST(Completion, ASmallSeededRunBeatsThePriorOnHeldOutHouses) {
  const std::vector<CompletionSample> train = synthetic(Split::train, 0, 12, 4, 6);
  const std::vector<CompletionSample> val = synthetic(Split::val, 0, 4, 4, 6);
  CompletionTrainSettings s = tiny_completion("small");
  s.epochs = 3;
  s.batch = 16;
  s.learning_rate = 3e-3;
  const EpochReport r = train_completion(train, val, s);
  const MapMetrics prior = evaluate_completion_prior(train, val);
  std::printf("small run: val mIoU %.1f (prior %.1f), room IoU %.1f (prior %.1f)\n", r.map.miou,
              prior.miou, r.map.class_iou[2], prior.class_iou[2]);
  EXPECT_GT(r.map.miou, prior.miou + 5) << "prior " << prior.miou;
  EXPECT_GT(r.map.class_iou[2], prior.class_iou[2] + 5) << "prior " << prior.class_iou[2];
  // The observed-region reference is at least the prior: it is the truth where seen, and
  // the agent has seen the room it stands in more often than the prior guesses it.
  const MapMetrics observed = evaluate_observed_ceiling(train, val);
  EXPECT_GE(observed.miou, prior.miou);
  EXPECT_GT(observed.here_recall, prior.here_recall);
  EXPECT_GT(r.map.here_recall, prior.here_recall);
}

TEST(AnticipationMapper, RunsAnEpisodeWithNormalisedBeliefsThatFillInAsItSees) {
  const std::vector<CompletionSample> samples = synthetic(Split::train, 0, 1, 1, 2);
  CompletionTrainSettings s = tiny_completion("mapper");
  // A segmenter that labels rooms: the map only counts points of pixels labelled as one (a
  // one-epoch net may call every pixel "no room").
  s.segmenter = tiny_segmenter().path;
  s.epochs = 1;
  train_completion(samples, samples, s);
  EXPECT_TRUE(is_anticipation_model(s.out));
  const House& house = generated_house(Split::val, 1);
  const Episode episode = first_episode(house, "anticipation-mapper-episode", 3);
  CameraSettings camera;
  camera.width = camera.height = 128;
  RendererSensors sensors(make_renderer("embree", house.scene, camera));
  Env env(house, &sensors);
  Observation o = env.reset(episode);
  AnticipationMapper mapper(s.out);
  mapper.reset();
  size_t first_seen = 0, last_seen = 0;
  for (int step = 0; step < 12 && !env.done(); ++step) {
    const BeliefMaps maps = mapper.update(o);
    for (int t = 0; t < kNumTargetTypes; ++t)
      for (int cell : {0, 2080, 4095}) {
        const int row = cell / kCells, col = cell % kCells;
        EXPECT_NEAR(maps.at(t, 0, row, col) + maps.at(t, 1, row, col) + maps.at(t, 2, row, col), 1,
                    1e-4);
      }
    size_t seen = 0;
    for (size_t at = 0; at < kPlane; ++at) seen += mapper.last_input()[at] > 0;
    (step == 0 ? first_seen : last_seen) = seen;
    o = env.step(step < 9 ? Action::turn_left : Action::move_forward);
  }
  EXPECT_GT(first_seen, 10u);
  EXPECT_GT(last_seen, first_seen);  // turning round shows more of the house
  mapper.reset();
  mapper.update(o);
  size_t after_reset = 0;
  for (size_t at = 0; at < kPlane; ++at) after_reset += mapper.last_input()[at] > 0;
  EXPECT_LT(after_reset, last_seen);
}

TEST(AnticipationMapper, BadModelFilesAreOneLineErrorsNamingTheFile) {
  const std::string dir = testing::scratch_dir("anticipation-bad");
  const std::string garbage = dir + "/garbage.pt";
  std::ofstream(garbage) << "not a model";
  try {
    check_anticipation_model(garbage);
    FAIL() << "accepted a garbage file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  try {
    check_anticipation_model(any_segmenter());
    FAIL() << "accepted a segmentation model as an anticipation model";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is a segmentation model"), std::string::npos) << e.what();
  }
  EXPECT_THROW(check_anticipation_model(dir + "/missing.pt"), Error);
}

TEST(Completion, FineTuningOnRenderedViewsStartsFromTheModelAndLearnsFromThem) {
  const std::vector<CompletionSample> synthetic_samples = synthetic(Split::train, 0, 1, 1, 4);
  CompletionTrainSettings s = tiny_completion("finetune-init");
  s.epochs = 2;
  train_completion(synthetic_samples, synthetic_samples, s);
  const House& house = generated_house(Split::val, 1);
  const Episode episode = first_episode(house, "anticipation-finetune-episode", 3);
  CameraSettings camera;
  camera.width = camera.height = 128;
  RendererSensors sensors(make_renderer("embree", house.scene, camera));
  const std::vector<CompletionSample> rendered =
      record_completion_samples(house, episode, sensors, s.out, 4);
  ASSERT_GE(rendered.size(), 5u);
  for (const CompletionSample& sample : rendered)
    ASSERT_EQ(sample.input.size(), kEvidenceChannels * kPlane);
  const MapMetrics before = evaluate_completion(s.out, rendered);
  CompletionTrainSettings f = tiny_completion("finetune");
  f.segmenter.clear();  // kept from the model it starts from
  f.init = s.out;
  f.width = 32;  // ignored: the init model's width is kept
  f.epochs = 60;
  f.batch = 8;
  f.learning_rate = 5e-3;
  const EpochReport r = train_completion(rendered, rendered, f);
  EXPECT_GT(r.map.miou, before.miou + 10) << "before " << before.miou;
  check_anticipation_model(f.out);
}

// The evidence crop an anticipation model's mapper makes of one rendered view: its
// segmenter's labels projected with depth, whatever its completion net.
std::vector<float> evidence_of(const std::string& model, const House& house,
                               const Episode& episode) {
  CameraSettings camera;
  camera.width = camera.height = 128;
  RendererSensors sensors(make_renderer("embree", house.scene, camera));
  Env env(house, &sensors);
  const Observation o = env.reset(episode);
  AnticipationMapper mapper(model);
  mapper.reset();
  mapper.update(o);
  return mapper.last_input();
}

TEST(Segmentation, TheDepthInputIsTheMeanOfEachBlockInBytes) {
  Observation o;
  o.width = o.height = 128;
  o.rgb.assign(128 * 128 * 3, 0);
  o.depth.resize(128 * 128);
  // Left half 0.2, right half 0.6, one corner beyond the range (clipped to 1).
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) o.depth[y * 128 + x] = x < 64 ? 0.2f : 0.6f;
  o.depth[0] = 3.f;
  const std::vector<uint8_t> depth = model_depth(o);
  ASSERT_EQ(depth.size(), 64u * 64u);
  EXPECT_EQ(depth[1], 51);              // 0.2 x 255
  EXPECT_EQ(depth[63 * 64 + 40], 153);  // 0.6 x 255
  EXPECT_EQ(depth[0], 102);             // (1 + 3 x 0.2) / 4 x 255
  o.depth.clear();
  EXPECT_THROW(model_depth(o), Error);
}

// The first shipped segmenters read RGB alone, the very first without the image-wide
// context layer; their files must still load as the nets they were trained as, and a
// mapper must see with each.
TEST(Segmentation, ModelsWithAndWithoutContextOrDepthLoadIntoMappers) {
  const std::vector<SegmentationSample> views = four_views("anticipation-seg-views", 3);
  const std::vector<CompletionSample> samples = synthetic(Split::train, 0, 1, 1, 2);
  const House& house = generated_house(Split::val, 1);
  const Episode episode = first_episode(house, "anticipation-mapper-episode", 3);
  for (const auto& [context, depth] :
       {std::pair{false, false}, std::pair{true, false}, std::pair{true, true}}) {
    const std::string name = std::string(context ? "context" : "plain") + (depth ? "-depth" : "");
    SegmentationTrainSettings seg = one_epoch_segmenter("seg-" + name);
    seg.context = context;
    seg.depth = depth;
    train_segmentation(views, views, seg);
    CompletionTrainSettings s = tiny_completion(name + "-mapper");
    s.segmenter = seg.out;
    s.epochs = 1;
    train_completion(samples, samples, s);
    // A file loaded as the wrong net would throw here: its parameters would not match.
    const std::vector<float> evidence = evidence_of(s.out, house, episode);
    EXPECT_EQ(evidence.size(), kEvidenceChannels * kPlane);
    const BeliefMaps maps = [&] {
      CameraSettings camera;
      camera.width = camera.height = 128;
      RendererSensors sensors(make_renderer("embree", house.scene, camera));
      Env env(house, &sensors);
      AnticipationMapper mapper(s.out);
      mapper.reset();
      return mapper.update(env.reset(episode));
    }();
    for (int t = 0; t < kNumTargetTypes; ++t)
      EXPECT_NEAR(maps.at(t, 0, 32, 32) + maps.at(t, 1, 32, 32) + maps.at(t, 2, 32, 32), 1, 1e-4)
          << name;
  }
}

// Resuming a run with flags that build another net (RGB instead of RGB-D, another width)
// stops with an error naming the checkpoint, and the model file is left as it was.
TEST(Segmentation, ResumingWithFlagsOfAnotherNetFailsAndKeepsTheModel) {
  const std::vector<SegmentationSample> views = four_views("anticipation-seg-views", 3);
  const SegmentationTrainSettings seg = one_epoch_segmenter("seg-resumed");
  train_segmentation(views, views, seg);
  const std::string before = read_file(seg.out);
  SegmentationTrainSettings other = seg;
  other.resume = true;
  other.depth = false;
  other.epochs = 2;
  try {
    train_segmentation(views, views, other);
    ADD_FAILURE() << "resumed an RGB-D checkpoint into an RGB net";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(seg.out + ".ckpt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(seg.out), before);
  // It still loads as the RGB-D net it is.
  CompletionTrainSettings s = tiny_completion("resumed-seg-mapper");
  s.segmenter = seg.out;
  s.epochs = 1;
  const std::vector<CompletionSample> samples = synthetic(Split::train, 0, 1, 1, 2);
  EXPECT_NO_THROW(train_completion(samples, samples, s));
}

TEST(Completion, ReplacingTheSegmenterKeepsTheCompletionNetAndSeesWithTheNewOne) {
  const std::vector<CompletionSample> samples = synthetic(Split::train, 0, 1, 1, 4);
  CompletionTrainSettings s = tiny_completion("replace-init");
  s.epochs = 1;
  train_completion(samples, samples, s);
  CompletionTrainSettings other = tiny_completion("replace-other");
  other.segmenter = tiny_segmenter().path;  // another segmenter, bundled by training
  other.epochs = 1;
  train_completion(samples, samples, other);
  const std::string replaced = testing::scratch_dir("anticipation-replaced") + "/mapper.pt";
  replace_segmenter(s.out, tiny_segmenter().path, replaced);
  check_anticipation_model(replaced);

  const MapMetrics kept = evaluate_completion(s.out, samples),
                   after = evaluate_completion(replaced, samples);
  EXPECT_EQ(after.miou, kept.miou);
  EXPECT_EQ(after.class_iou, kept.class_iou);
  const House& house = generated_house(Split::val, 1);
  const Episode episode = first_episode(house, "anticipation-replace-episode", 3);
  const std::vector<float> old_view = evidence_of(s.out, house, episode),
                           new_view = evidence_of(replaced, house, episode);
  EXPECT_EQ(new_view, evidence_of(other.out, house, episode));
  EXPECT_NE(new_view, old_view) << "the two segmenters label the view alike: no test";
  EXPECT_THROW(replace_segmenter(s.out, s.out, replaced + ".bad"), Error);
}

}  // namespace
}  // namespace unscene
