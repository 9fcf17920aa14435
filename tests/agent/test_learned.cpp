#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>

#include "agent/evidence_map.h"
#include "agent/learned.h"
#include "agent/model_file.h"
#include "agent/model_header.h"
#include "agent/nets.h"
#include "agent/presets.h"
#include "agent/training.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/io.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;

nets::MapperConfig small_mapper(const std::string& variant) {
  nets::MapperConfig c;
  c.variant = variant;
  c.width = 8;
  c.feature = 32;
  c.fuse = 32;
  c.hidden = 32;
  return c;
}

using testing::error_of;

// FastConv2d is Conv2d computed by oneDNN: the same outputs and gradients for the shapes the
// nets use (strides, dilations, 1 x 1 and 4 x 4 kernels, batch 1 and more, channels-last or
// not), and the same parameter names, so model files load into either.
TEST(Nets, FastConv2dComputesWhatConv2dComputes) {
  torch::manual_seed(3);
  struct Case {
    int in, out, kernel, stride, padding, dilation, batch, size;
  };
  for (const Case& c : {Case{5, 16, 3, 1, 1, 1, 1, 64}, Case{64, 64, 3, 1, 1, 1, 1, 16},
                        Case{64, 128, 3, 2, 1, 1, 2, 16}, Case{128, 128, 3, 1, 2, 2, 1, 8},
                        Case{16, 32, 4, 2, 1, 1, 3, 32}, Case{24, 7, 1, 1, 0, 1, 4, 64}}) {
    const auto options = torch::nn::Conv2dOptions(c.in, c.out, c.kernel)
                             .stride(c.stride)
                             .padding(c.padding)
                             .dilation(c.dilation);
    torch::nn::Conv2d plain(options);
    nets::FastConv2d fast(options);
    {
      torch::NoGradGuard no_grad;
      fast->weight.copy_(plain->weight);
      fast->bias.copy_(plain->bias);
    }
    EXPECT_EQ(fast->named_parameters().keys(), plain->named_parameters().keys());
    for (bool last : {false, true}) {
      torch::Tensor x = torch::randn({c.batch, c.in, c.size, c.size});
      if (last) x = nets::channels_last(x);
      const torch::Tensor a = plain->forward(x), b = fast->forward(x);
      ASSERT_EQ(a.sizes(), b.sizes());
      EXPECT_LT((a - b).abs().max().item<float>(), 1e-4) << c.in << " -> " << c.out;
      (a * a).sum().backward();
      (b * b).sum().backward();
      EXPECT_LT((plain->weight.grad() - fast->weight.grad()).abs().max().item<float>(),
                1e-3 * (1 + plain->weight.grad().abs().max().item<float>()));
      plain->zero_grad();
      fast->zero_grad();
    }
  }
}

TEST(Nets, MapperAndPointShapes) {
  torch::manual_seed(0);
  torch::Generator generator = at::detail::createCPUGenerator(1);
  for (const char* variant : {"lstm", "lstm-nomaps", "cnn"}) {
    SCOPED_TRACE(variant);
    nets::MapperNet net(small_mapper(variant));
    net->eval();
    const torch::Tensor features = net->encode_images(torch::rand({3, 3, 64, 64}));
    EXPECT_EQ(features.sizes(), (std::vector<int64_t>{3, 32}));
    nets::LstmState state;
    const torch::Tensor actions = torch::tensor({-1, 0, 3}, torch::kLong);
    const torch::Tensor logits =
        net->step(features, actions, nets::random_maps(3, generator), {}, state);
    EXPECT_EQ(logits.sizes(), (std::vector<int64_t>{3, 5, 3, 64, 64}));
    EXPECT_EQ(state.h.defined(), std::string(variant) != "cnn");
  }
  for (const char* variant : {"maps", "nomaps"}) {
    nets::PointConfig c;
    c.variant = variant;
    c.width = 8;
    nets::PointNet net(c);
    const torch::Tensor targets = torch::tensor({0, 1, 2, 4}, torch::kLong);
    const torch::Tensor maps = c.uses_maps()
                                   ? nets::target_maps(nets::random_maps(4, generator), targets)
                                   : torch::Tensor();
    const torch::Tensor logits = net->forward(torch::rand({4, 3, 64, 64}), maps, targets);
    EXPECT_EQ(logits.sizes(), (std::vector<int64_t>{4, 64 * 64}));
    EXPECT_EQ(net->point(logits).sizes(), (std::vector<int64_t>{4, 2}));
  }
  const torch::Tensor hot = nets::action_one_hot(torch::tensor({-1, 2}, torch::kLong));
  EXPECT_EQ(hot.sizes(), (std::vector<int64_t>{2, 32}));
  EXPECT_EQ(hot[0].sum().item<float>(), 0);
  EXPECT_EQ(hot[1][2].item<float>(), 1);
  const torch::Tensor random = nets::random_maps(2, generator).view({2, 5, 3, 64, 64});
  EXPECT_NEAR(random.sum(2).min().item<float>(), 1, 1e-5);
  EXPECT_NEAR(random.sum(2).max().item<float>(), 1, 1e-5);
}

// A few shortest-path trajectories in the two small test houses, as `train collect`
// records them (64 x 64 sensors, so the model image is the view itself).
const TrainingData& two_house_data() {
  static const TrainingData data = [] {
    const std::string dir = testing::write_plans(
        "learned-houses", {testing::two_room_plan(), testing::three_room_plan()});
    const HouseSet houses(dir);
    EpisodeSettings settings;
    settings.min_geodesic = 2;
    const auto episodes = generate_episodes(houses, houses.ids(), 6, 3, settings);
    TrainingData d;
    d.has_geometry = true;
    for (const Episode& e : episodes) {
      const House& house = houses.get(e.scene_id);
      CameraSettings camera;
      camera.width = camera.height = 64;
      RendererSensors sensors(make_renderer("embree", house.scene, camera));
      d.trajectories.push_back(record_shortest_path(house, e, sensors));
    }
    return d;
  }();
  return data;
}

std::string scratch_model(const std::string& name) {
  return testing::scratch_dir("learned-" + name) + "/" + name + ".pt";
}

TEST(Dataset, RoundTripsAndRejectsATruncatedFile) {
  const TrainingData& data = two_house_data();
  ASSERT_EQ(data.trajectories.size(), 6u);
  const std::string dir = testing::scratch_dir("dataset");
  write_training_data(dir, data, "{}\n");
  const TrainingData back = read_training_data(dir);
  ASSERT_EQ(back.step_count(), data.step_count());
  const TrainingStep& a = data.trajectories[2].steps[3];
  const TrainingStep& b = back.trajectories[2].steps[3];
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.crops, b.crops);
  EXPECT_EQ(a.geometry, b.geometry);
  EXPECT_EQ(a.colour, b.colour);
  EXPECT_TRUE(back.has_geometry);
  EXPECT_EQ(a.previous_action, b.previous_action);
  EXPECT_NEAR(a.gps.x(), b.gps.x(), 1e-5);
  // Cut the file short: the error names it.
  const fs::path file = fs::path(dir) / "trajectories.bin.gz";
  fs::resize_file(file, fs::file_size(file) / 2);
  try {
    read_training_data(dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_training_data(testing::scratch_dir("dataset-empty")), Error);
}

// Data written again a trajectory at a time is, byte for byte, the same file; a writer given fewer
// trajectories than it was told refuses to finish, and one abandoned leaves the data the
// directory held, with no temporary file, and a directory it made removed.
TEST(Dataset, AWriterAbandonedHalfWayLeavesWhatWasThere) {
  const TrainingData& data = two_house_data();
  const fs::path dir = testing::scratch_dir("dataset-writer");
  write_training_data(dir, data, "{\"whole\": true}\n");
  const std::string before = read_file(dir / "trajectories.bin.gz");
  {
    TrainingDataWriter writer(dir, data, data.trajectories.size());
    writer.add(data.trajectories[0]);
    EXPECT_THROW(writer.finish("{}\n"), Error);
  }
  EXPECT_EQ(read_file(dir / "trajectories.bin.gz"), before);
  EXPECT_EQ(read_file(dir / "manifest.json"), "{\"whole\": true}\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), {}), 2);
  {
    TrainingDataWriter writer(dir, data, data.trajectories.size());
    for (const Trajectory& t : data.trajectories) writer.add(t);
    EXPECT_THROW(writer.add(data.trajectories[0]), Error);
    EXPECT_EQ(writer.steps(), data.step_count());
    writer.finish("{}\n");
  }
  EXPECT_EQ(read_file(dir / "trajectories.bin.gz"), before);
  const fs::path fresh = dir / "never-finished";
  { TrainingDataWriter writer(fresh, data, 1); }
  EXPECT_FALSE(fs::exists(fresh));
}

// A mapper that rides along a collection: its maps say, in class 0, which step it is.
class StepCountingMapper : public Mapper {
 public:
  void reset() override { step_ = 0; }
  BeliefMaps update(const Observation&) override {
    BeliefMaps maps(kCropCells);
    const float p = static_cast<float>(std::min(step_++, 100)) / 100;
    for (int type = 0; type < kNumTargetTypes; ++type)
      for (int cell = 0; cell < kCropCells * kCropCells; ++cell) {
        maps.at(type, 0, cell / kCropCells, cell % kCropCells) = p;
        maps.at(type, 2, cell / kCropCells, cell % kCropCells) = 1 - p;
      }
    return maps;
  }

 private:
  int step_ = 0;
};

// The recorded maps are the mapper's at each step, kept in order and through a file; the
// aim point lies deeper in the target room than P_GT.
TEST(Dataset, RecordsARidingMappersMapsAndTheAimPoint) {
  const std::string dir = testing::write_plans("recorded-houses", {testing::two_room_plan()});
  const HouseSet houses(dir);
  EpisodeSettings settings;
  settings.min_geodesic = 2;
  const Episode e = generate_episodes(houses, houses.ids(), 1, 5, settings).at(0);
  CameraSettings camera;
  camera.width = camera.height = 64;
  RendererSensors sensors(make_renderer("embree", houses.get(e.scene_id).scene, camera));
  StepCountingMapper mapper;
  TrainingData data;
  data.has_maps = true;
  data.trajectories.push_back(record_shortest_path(houses.get(e.scene_id), e, sensors, &mapper));
  const Trajectory& t = data.trajectories[0];
  ASSERT_GT(t.steps.size(), 3u);
  for (size_t k = 0; k < t.steps.size(); ++k) {
    ASSERT_EQ(t.steps[k].maps.size(), 3u * 64 * 64);
    const int expected = static_cast<int>(std::lround(std::min<double>(k, 100) / 100 * 255));
    EXPECT_EQ(t.steps[k].maps[0], expected) << k;                       // class 0
    EXPECT_NEAR(t.steps[k].maps[2 * 64 * 64], 255 - expected, 1) << k;  // class 2, rounded
  }
  EXPECT_GT((t.aim - t.goal).norm(), 0.1);
  const House& house = houses.get(e.scene_id);
  const Vec3 aim = EpisodeFrame(e.start_pose()).to_world(t.aim);
  EXPECT_TRUE(house.scene.in_room_of_type(aim, e.target, 0.4));

  const std::string out = testing::scratch_dir("dataset-recorded");
  write_training_data(out, data, "{}\n");
  const TrainingData back = read_training_data(out);
  EXPECT_TRUE(back.has_maps);
  EXPECT_EQ(back.trajectories[0].steps.back().maps, t.steps.back().maps);
  EXPECT_NEAR((back.trajectories[0].aim - t.aim).norm(), 0, 1e-5);
}

// An agent that leaves the shortest path has each step labelled with the room of the type
// nearest where it stands, which may not be the episode's; the labels survive a file (format
// 4). On the shortest path they stay the episode's own.
TEST(Dataset, AnAgentsStepsCarryThePointsOfWhereTheyStand) {
  const std::string dir = testing::write_plans("agent-driven", {testing::three_room_plan()});
  const HouseSet houses(dir);
  EpisodeSettings settings;
  settings.straight_ratio = 0;
  const auto episodes = generate_episodes(houses, houses.ids(), 40, 3, settings);
  CameraSettings camera;
  camera.width = camera.height = 64;
  TrainingData data;
  data.has_geometry = data.has_step_points = true;
  for (const Episode& e : episodes) {
    if (e.target != RoomType::bedroom) continue;
    const House& house = houses.get(e.scene_id);
    RendererSensors sensors(make_renderer("embree", house.scene, camera));
    const std::string preset = data.trajectories.empty() ? "shortest-path" : "random";
    data.trajectories.push_back(
        record_agent_episode(house, e, sensors, {preset, "planner"}, 7, false));
    if (data.trajectories.size() == 4) break;
  }
  ASSERT_EQ(data.trajectories.size(), 4u);
  for (const TrainingStep& s : data.trajectories[0].steps) {
    EXPECT_NEAR((data.trajectories[0].goal_at(s) - data.trajectories[0].goal).norm(), 0, 0.3);
    EXPECT_TRUE(s.maps.empty());
  }
  int steps = 0;
  for (const Trajectory& t : data.trajectories) {
    const Episode& e = *std::find_if(episodes.begin(), episodes.end(), [&](const Episode& x) {
      return x.episode_id == t.episode_id;
    });
    const EpisodeFrame frame(e.start_pose());
    const House& house = houses.get(e.scene_id);
    for (const TrainingStep& s : t.steps) {
      ASSERT_TRUE(s.goal && s.aim);
      const Vec3 p = frame.to_world(s.gps);
      const double to_own = house.navmesh.geodesic_distance(p, frame.to_world(*s.goal));
      EXPECT_LE(to_own, house.navmesh.geodesic_distance(p, e.goal_position()) + 0.3);
      EXPECT_TRUE(house.scene.in_room_of_type(frame.to_world(*s.aim), e.target, 0.4));
      ++steps;
    }
  }
  EXPECT_GT(steps, 100);
  const std::string out = testing::scratch_dir("dataset-agent-driven");
  write_training_data(out, data, "{}\n");
  const TrainingData back = read_training_data(out);
  EXPECT_TRUE(back.has_step_points);
  const TrainingStep &a = data.trajectories[3].steps.back(), &b = back.trajectories[3].steps.back();
  EXPECT_NEAR((*a.goal - *b.goal).norm(), 0, 1e-5);
  EXPECT_NEAR((*a.aim - *b.aim).norm(), 0, 1e-5);
  // Data of format 3 carries no step points; each step has its trajectory's.
  data.has_step_points = false;
  write_training_data(out, data, "{}\n");
  const TrainingData old = read_training_data(out);
  EXPECT_FALSE(old.has_step_points);
  EXPECT_FALSE(old.trajectories[3].steps.back().goal.has_value());
  EXPECT_EQ(old.trajectories[3].goal_at(old.trajectories[3].steps.back()),
            old.trajectories[3].goal);
}

// Data whose recorded maps are the true crops (one-hot): training on them is training on
// ground-truth maps, and the belief-map rule is the nearest-cell rule.
TrainingData with_true_crops_recorded(TrainingData data) {
  data.has_maps = true;
  for (Trajectory& t : data.trajectories)
    for (TrainingStep& step : t.steps) {
      const std::vector<uint8_t>& crop = step.crops[index_of(t.target)];
      step.maps.assign(3 * crop.size(), 0);
      for (size_t i = 0; i < crop.size(); ++i) step.maps[crop[i] * crop.size() + i] = 255;
    }
  return data;
}

// A mapper run at small_mapper's sizes on one thread.
MapperTrainSettings small_mapper_run(const std::string& name, int epochs, int batch,
                                     double learning_rate) {
  MapperTrainSettings s;
  s.out = scratch_model(name);
  s.epochs = epochs;
  s.batch = batch;
  s.learning_rate = learning_rate;
  const nets::MapperConfig c = small_mapper("lstm");
  s.width = c.width;
  s.feature = c.feature;
  s.fuse = c.fuse;
  s.hidden = c.hidden;
  s.threads = 1;
  return s;
}

TEST(Training, ATinyMapperRunOnTwoHousesHalvesItsLoss) {
  const TrainingData& data = two_house_data();
  MapperTrainSettings s = small_mapper_run("tiny-mapper", 12, 2, 3e-3);
  s.prior_init = false;  // from chance, so that the loss shows what the network learns
  std::vector<double> losses;
  TrainHooks hooks;
  hooks.epoch_done = [&](const EpochReport& r) { losses.push_back(r.train_loss); };
  const EpochReport last = train_mapper(data, data, s, hooks);
  ASSERT_EQ(losses.size(), 12u);
  // The first epoch starts from chance, 5 ln 3 = 5.49 summed over the five types.
  EXPECT_GT(losses.front(), 3.5);
  EXPECT_LT(losses.back(), 0.5 * losses.front());
  EXPECT_GT(last.map.cells, 0u);
  EXPECT_TRUE(fs::exists(s.out));
  EXPECT_TRUE(fs::exists(s.out + ".ckpt"));

  // Resuming a finished run trains no more epochs; resuming after 12 to 13 trains one.
  s.resume = true;
  losses.clear();
  train_mapper(data, data, s, hooks);
  EXPECT_TRUE(losses.empty());
  s.epochs = 13;
  train_mapper(data, data, s, hooks);
  EXPECT_EQ(losses.size(), 1u);
}

torch::Tensor step_pose(const TrainingStep& s) {
  return torch::tensor({static_cast<float>(s.gps.x()), static_cast<float>(s.gps.y()),
                        static_cast<float>(s.compass)})
      .view({1, 3});
}

torch::Tensor step_crops(const TrainingStep& s) {
  torch::Tensor t = torch::empty({1, kNumTargetTypes, kCropCells, kCropCells}, torch::kLong);
  for (int r = 0; r < kNumTargetTypes; ++r)
    for (int i = 0; i < kCropCells * kCropCells; ++i) t[0][r].view({-1})[i] = s.crops[r][i];
  return t;
}

// The aligned mapper's memory: the true crops of one step, warped by the GPS+compass change
// to the next, are that step's true crops (but where the move uncovers cells), and more so
// than the unwarped crops on the steps that turn.
TEST(Nets, WarpedCropsOfOneStepAreTheCropsOfTheNext) {
  const TrainingData& data = two_house_data();
  double warped_agree = 0, unwarped_agree = 0, cells = 0;
  int turns = 0;
  for (const Trajectory& t : data.trajectories)
    for (size_t k = 0; k + 1 < t.steps.size(); ++k) {
      const TrainingStep &a = t.steps[k], &b = t.steps[k + 1];
      if (b.previous_action == 1) continue;  // forward: a small shift either way
      ++turns;
      const torch::Tensor maps = nets::one_hot_maps(step_crops(a));
      const torch::Tensor warped = nets::warp_maps(maps, step_pose(a), step_pose(b))
                                       .view({1, kNumTargetTypes, 3, kCropCells, kCropCells});
      const torch::Tensor truth = step_crops(b);
      // Cells whose source lies inside the earlier crop carry a whole distribution.
      const torch::Tensor inside = warped.sum(2).gt(0.99);
      const torch::Tensor before = step_crops(a);
      warped_agree += warped.argmax(2).eq(truth).logical_and(inside).sum().item<double>();
      unwarped_agree += before.eq(truth).logical_and(inside).sum().item<double>();
      cells += inside.sum().item<double>();
    }
  ASSERT_GT(turns, 5);
  ASSERT_GT(cells, 0);
  EXPECT_GT(warped_agree / cells, 0.97);
  EXPECT_LT(unwarped_agree / cells, warped_agree / cells - 0.02);
  // No motion is the identity.
  const TrainingStep& s = data.trajectories[0].steps[0];
  const torch::Tensor maps = nets::one_hot_maps(step_crops(s));
  EXPECT_TRUE(torch::allclose(nets::warp_maps(maps, step_pose(s), step_pose(s)), maps, 1e-4, 1e-4));
}

// The view in the crop: what it calls floor lies inside the house, it sees some, and cells
// it did not see have no colour.
TEST(Nets, ViewGeometryPutsTheFloorItSeesInsideTheHouse) {
  const TrainingData& data = two_house_data();
  double floor = 0, floor_inside = 0;
  for (const Trajectory& t : data.trajectories)
    for (const TrainingStep& s : t.steps) {
      ASSERT_EQ(s.geometry.size(), static_cast<size_t>(kCropCells * kCropCells));
      ASSERT_EQ(s.colour.size(), s.geometry.size() * kViewColourChannels);
      for (size_t i = 0; i < s.geometry.size(); ++i) {
        if (s.geometry[i] == 1) {
          ++floor;
          floor_inside += s.crops[0][i] != 0;  // class 0: outside the house
        }
        // A cell with no floor point has no floor colour.
        const size_t plane = s.geometry.size();
        if (s.geometry[i] == 0) {
          EXPECT_EQ(s.colour[i] + s.colour[plane + i] + s.colour[2 * plane + i], 0);
        }
      }
    }
  EXPECT_GT(floor / data.step_count(), 20);  // cells a view
  // Not all: the lawn seen through windows, and floor at a wall in a cell the crop calls outside.
  EXPECT_GT(floor_inside / floor, 0.9);
}

// Issue 13's check that the paper's mapper can learn at all: with the aligned path, 20
// epochs of 3 episodes (4-step windows, 100 updates) fit them better than their own per-cell
// frequency prior, the room class included (measured: mIoU 49.6 against 44.7, room IoU 20.2
// against 13.5; a mapper that learns nothing stays on the prior), and its model file says
// the same at inference. The global path alone stays on the prior (docs/results.md).
TEST(Training, TheAlignedMapperFitsThreeEpisodesBeyondTheirPrior) {
  TrainingData few;
  few.has_geometry = true;
  few.trajectories.assign(two_house_data().trajectories.begin(),
                          two_house_data().trajectories.begin() + 3);
  MapperTrainSettings s = small_mapper_run("aligned-mapper", 20, 3, 1e-2);
  s.aligned = true;
  s.teacher_forcing = 0;
  s.window = 4;
  const MapMetrics prior = evaluate_frequency_prior(few, few);
  const EpochReport last = train_mapper(few, few, s, {});
  EXPECT_GT(last.map.miou, prior.miou + 3) << "prior " << prior.miou;
  EXPECT_GT(last.map.class_iou[2], prior.class_iou[2] + 4) << "prior " << prior.class_iou[2];
  EXPECT_NEAR(evaluate_mapper(s.out, few).miou, last.map.miou, 2.0);
}

// The first trajectories of `data` holding at least `steps` steps, and the rest.
std::pair<TrainingData, TrainingData> split_steps(const TrainingData& data, size_t steps) {
  std::pair<TrainingData, TrainingData> out;
  for (const Trajectory& t : data.trajectories)
    (out.first.step_count() < steps ? out.first : out.second).trajectories.push_back(t);
  return out;
}

PointTrainSettings small_point_run(const std::string& name, const std::string& maps) {
  PointTrainSettings s;
  s.out = scratch_model(name);
  s.maps = maps;
  s.width = 16;
  s.image_features = 0;
  s.learning_rate = 3e-3;
  s.batch = 8;
  return s;
}

// The crops and the point share one frame: where P_GT lies in the crop, its cell (or a
// neighbour: the cell centres are up to 0.29 m from it, the room's margin 0.2 m) is of the
// target type.
TEST(PointNet, CropCellsAndTheAgentFrameAgree) {
  const torch::Tensor cells = nets::crop_cell_points();
  EXPECT_NEAR(cells[0][0].item<float>(), 12.796875, 1e-4);   // row 0: farthest ahead
  EXPECT_NEAR(cells[0][1].item<float>(), -12.796875, 1e-4);  // column 0: farthest left
  EXPECT_NEAR(cells[64 * 64 - 1][0].item<float>(), -12.796875, 1e-4);
  int checked = 0;
  for (const Trajectory& t : two_house_data().trajectories)
    for (const TrainingStep& step : t.steps) {
      const Eigen::Vector2d p = to_agent_frame(step.gps, step.compass, t.goal);
      const int row = static_cast<int>(std::floor(32 - p.x() / (26.0 / 64)));
      const int col = static_cast<int>(std::floor(32 + p.y() / (26.0 / 64)));
      if (row < 1 || row > 62 || col < 1 || col > 62) continue;
      bool in_room = false;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc)
          in_room |= step.crops[index_of(t.target)][(row + dr) * 64 + col + dc] == 2;
      EXPECT_TRUE(in_room) << t.episode_id;
      ++checked;
    }
  EXPECT_GT(checked, 50);
  // The nearest-cell rule is then close to P_GT in these small houses.
  const PointMetrics rule = evaluate_nearest_cell_rule(two_house_data());
  EXPECT_EQ(rule.samples, two_house_data().step_count());
  EXPECT_LT(rule.error_m, 3.0);
}

// The heatmap learns its training steps: about 50 steps with ground-truth maps, to well
// Two candidate rooms: one likeliest cell on the left holding a third of the mass, and a
// spread of less likely cells on the right holding two thirds. The argmax takes the lone
// cell, the mean the empty floor between them, the median a cell of the spread (on its side
// facing the lone cell, which pulls it): nearest most of the mass.
TEST(PointNet, TheMedianDecodingIsALikelyCellNearestTheMassOnAverage) {
  torch::Tensor logits = torch::full({1, 64 * 64}, -30.0);
  auto cell = [](int row, int col) { return row * 64 + col; };
  logits[0][cell(32, 8)] = 2.0;  // alone, the likeliest
  for (int row = 30; row <= 34; ++row)
    for (int col = 54; col <= 56; ++col) logits[0][cell(row, col)] = 0.0;
  const torch::Tensor cells = nets::crop_cell_points();
  const torch::Tensor argmax = nets::decode_points(logits, "argmax");
  const torch::Tensor mean = nets::decode_points(logits, "mean");
  const torch::Tensor median = nets::decode_points(logits, "median");
  EXPECT_TRUE(argmax[0].equal(cells[cell(32, 8)]));
  EXPECT_NEAR(mean[0][1].item<float>(), 3.2, 0.2);  // metres right: 6 m from either room
  EXPECT_TRUE(median[0].equal(cells[cell(32, 54)])) << median;
  // With the lone cell far likelier, the median is it.
  logits[0][cell(32, 8)] = 6.0;
  EXPECT_TRUE(nets::decode_points(logits, "median")[0].equal(cells[cell(32, 8)]));
  nets::PointConfig config;
  config.decode = "mode";
  EXPECT_THROW(nets::PointNet{config}, Error);
}

// under a metre (the cells are 0.41 m). Resuming the finished run trains no more epochs.
TEST(Training, TheHeatmapPointNetLearnsFiftyStepsWithGroundTruthMaps) {
  const TrainingData train = split_steps(two_house_data(), 50).first;
  ASSERT_GE(train.step_count(), 50u);
  ASSERT_LE(train.step_count(), 120u);
  PointTrainSettings s = small_point_run("overfit-point", "gt");
  s.epochs = 24;
  s.mirror = false;
  std::vector<double> losses;
  TrainHooks hooks;
  hooks.epoch_done = [&](const EpochReport& r) { losses.push_back(r.train_loss); };
  const EpochReport last = train_point(train, train, s, hooks);
  ASSERT_EQ(losses.size(), 24u);
  EXPECT_LT(losses.back(), 0.5 * losses.front());
  EXPECT_LT(last.point.error_m, 0.3);
  EXPECT_EQ(last.point.samples, train.step_count());
  ASSERT_EQ(last.point_by_decode.size(), nets::kPointDecodings.size());
  for (const auto& [decode, m] : last.point_by_decode)
    if (decode == last.point_decode) {
      EXPECT_DOUBLE_EQ(m.relative_error, last.point.relative_error);
    }
  for (const auto& [decode, m] : last.point_by_decode)
    EXPECT_GE(m.relative_error, last.point.relative_error) << decode;
  // The file gives the reported decoding's points.
  EXPECT_EQ(nets::load_point(s.out)->config.decode, last.point_decode);
  s.resume = true;
  losses.clear();
  train_point(train, train, s, hooks);
  EXPECT_TRUE(losses.empty());
  // Its L1 term weighed as the relative error weighs each step, it learns them as well.
  s.resume = false;
  s.relative_loss = true;
  s.out = scratch_model("overfit-point-relative");
  EXPECT_LT(train_point(train, train, s).point.error_m, 0.3);
}

// `--maps recorded` learns from the data's recorded maps: with the true crops recorded, it
// learns fifty steps as the ground-truth run does, and its rule is the nearest-cell rule.
TEST(Training, TheHeatmapLearnsFromRecordedMaps) {
  const TrainingData train = with_true_crops_recorded(split_steps(two_house_data(), 50).first);
  const PointMetrics rule = evaluate_nearest_cell_rule(train);
  const PointMetrics belief_rule = evaluate_belief_rule(train);
  EXPECT_NEAR(belief_rule.error_m, rule.error_m, 1e-6);
  PointTrainSettings s = small_point_run("recorded-point", "recorded");
  s.epochs = 24;
  s.mirror = false;
  const EpochReport last = train_point(train, train, s);
  EXPECT_LT(last.point.error_m, 0.3);
  // Without recorded maps the option is refused, naming what is missing.
  s.out = scratch_model("recorded-missing");
  const std::string e = error_of([&] { train_point(two_house_data(), two_house_data(), s); });
  EXPECT_NE(e.find("train collect --mapper"), std::string::npos) << e;
}

// On held-out steps, a short run with ground-truth maps beats the same run without maps
// (the per-type spatial prior).
TEST(Training, WithMapsTheHeatmapBeatsThePriorOnHeldOutSteps) {
  const auto [train, val] = split_steps(two_house_data(), 150);
  ASSERT_FALSE(val.trajectories.empty());
  std::map<std::string, PointMetrics> last;
  for (const char* maps : {"gt", "none"}) {
    PointTrainSettings s = small_point_run(std::string("heldout-") + maps, maps);
    s.epochs = 4;
    last[maps] = train_point(train, val, s).point;
  }
  EXPECT_LT(last["gt"].relative_error, last["none"].relative_error);
  EXPECT_LT(last["gt"].error_m, 1.5);
  // And the prior that needs no training: the type's mean point.
  const PointMetrics prior = evaluate_point_prior(train, val, "aim");
  EXPECT_EQ(prior.samples, val.step_count());
  EXPECT_LT(last["gt"].relative_error, prior.relative_error);
}

// Observations of one episode in the two-room house.
std::vector<Observation> observations(int steps) {
  const auto house = House::build(testing::two_room_plan());
  CameraSettings camera;
  camera.width = camera.height = 96;
  RendererSensors sensors(make_renderer("embree", house->scene, camera));
  Env env(*house, &sensors);
  Episode e;
  e.episode_id = "0";
  e.scene_id = house->plan().id;
  e.start_position = Vec3(1.5, 0, 3);
  e.target = RoomType::bedroom;
  e.goals = {{Vec3(6.5, 0, 2.5), kSuccessMargin, 0, RoomType::bedroom}};
  e.aim_position = e.goals[0].position;
  std::vector<Observation> out{env.reset(e)};
  const Action turns[] = {Action::turn_left, Action::move_forward, Action::turn_right};
  for (int i = 0; i < steps - 1; ++i) out.push_back(env.step(turns[i % 3]));
  return out;
}

std::string saved_mapper(const std::string& name, nets::MapperNet& net) {
  const std::string path = scratch_model(name);
  nets::save_mapper(net, path);
  return path;
}

// A net with a submodule named after a Python keyword, as the segmenter's "global": torch's
// own module archive writes TorchScript that cannot be read back.
struct KeywordNet : torch::nn::Module {
  torch::nn::Linear global{nullptr}, head{nullptr};
  KeywordNet() {
    global = register_module("global", torch::nn::Linear(3, 4));
    head = register_module("head", torch::nn::Linear(4, 2));
  }
};

TEST(LearnedModels, ACheckpointRoundTripsWhateverItsModulesAreCalled) {
  const auto dir = std::filesystem::temp_directory_path() / "unscene-keyword-checkpoint";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "net.ckpt").string();
  torch::manual_seed(3);
  KeywordNet saved;
  torch::optim::Adam optimizer(saved.parameters(), torch::optim::AdamOptions(1e-2));
  const torch::Tensor x = torch::randn({5, 3});
  for (int i = 0; i < 3; ++i) {  // some optimiser state to keep
    optimizer.zero_grad();
    saved.head(saved.global(x)).square().sum().backward();
    optimizer.step();
  }
  model_file::save_checkpoint(saved, optimizer, 7, path);
  torch::manual_seed(4);
  KeywordNet loaded;
  torch::optim::Adam resumed(loaded.parameters(), torch::optim::AdamOptions(1e-2));
  EXPECT_EQ(model_file::load_checkpoint(loaded, resumed, path), 7);
  EXPECT_TRUE(torch::equal(saved.head(saved.global(x)), loaded.head(loaded.global(x))));
  // The optimiser's state came along: one more step moves both nets alike.
  for (auto* pair : {&optimizer, &resumed}) {
    KeywordNet& net = pair == &optimizer ? saved : loaded;
    pair->zero_grad();
    net.head(net.global(x)).square().sum().backward();
    pair->step();
  }
  EXPECT_TRUE(torch::allclose(saved.head(saved.global(x)), loaded.head(loaded.global(x))));
  std::filesystem::remove_all(dir);
}

// A checkpoint that is not one, whole or cut short, is an error naming the file, whatever
// part of libtorch refuses it (c10::Error, or TorchScript's own parse errors).
TEST(LearnedModels, ABrokenCheckpointIsAnErrorNamingItsFile) {
  const auto dir = std::filesystem::temp_directory_path() / "unscene-broken-checkpoint";
  std::filesystem::create_directories(dir);
  torch::nn::Linear net(3, 2);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(1e-3));
  const std::string good = (dir / "good.ckpt").string();
  model_file::save_checkpoint(*net, optimizer, 4, good);
  EXPECT_EQ(model_file::load_checkpoint(*net, optimizer, good), 4);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::map<std::string, std::string> broken = {
      {"text.ckpt", "not a checkpoint\n"}, {"cut.ckpt", bytes.substr(0, bytes.size() / 2)}};
  for (const auto& [name, content] : broken) {
    const std::string path = (dir / name).string();
    std::ofstream(path, std::ios::binary) << content;
    try {
      model_file::load_checkpoint(*net, optimizer, path);
      ADD_FAILURE() << name << " loaded";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": cannot resume from this checkpoint", 0), 0u)
          << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(LearnedModels, SaveAndLoadGiveIdenticalOutputs) {
  torch::manual_seed(3);
  nets::MapperNet net(small_mapper("lstm"));
  net->eval();
  const std::string path = saved_mapper("identical", net);
  nets::MapperNet loaded = nets::load_mapper(path);
  torch::NoGradGuard no_grad;
  const torch::Tensor rgb = torch::rand({2, 3, 64, 64});
  torch::Generator g1 = at::detail::createCPUGenerator(9), g2 = at::detail::createCPUGenerator(9);
  nets::LstmState s1, s2;
  const torch::Tensor actions = torch::tensor({-1, 1}, torch::kLong);
  const torch::Tensor a =
      net->step(net->encode_images(rgb), actions, nets::random_maps(2, g1), {}, s1);
  const torch::Tensor b =
      loaded->step(loaded->encode_images(rgb), actions, nets::random_maps(2, g2), {}, s2);
  EXPECT_TRUE(torch::equal(a, b));
}

TEST(LearnedModels, SeededInferenceIsDeterministic) {
  torch::manual_seed(4);
  nets::MapperNet net(small_mapper("lstm"));
  {
    // A new mapper's logit layers start at zero (it outputs its prior whatever it is given);
    // random weights stand in for a trained mapper that reads its input.
    torch::NoGradGuard no_grad;
    for (torch::Tensor& p : net->parameters()) p.normal_(0, 0.1);
  }
  net->eval();
  const std::string path = saved_mapper("deterministic", net);
  const auto obs = observations(8);
  auto run = [&](uint64_t seed) {
    LearnedMapper mapper(path, seed);
    mapper.reset();
    std::vector<std::vector<float>> maps;
    for (const Observation& o : obs) maps.push_back(mapper.update(o).probability);
    return maps;
  };
  const auto first = run(5), again = run(5), other = run(6);
  EXPECT_EQ(first, again);
  EXPECT_NE(first[0], other[0]);  // the random input map of t = 0 differs
  ASSERT_EQ(first[0].size(), 5u * 3 * 64 * 64);
  double sum = 0;
  for (int c = 0; c < 3; ++c) sum += first[3][c * 64 * 64 + 100];
  EXPECT_NEAR(sum, 1, 1e-5);  // probabilities over the three classes
}

TEST(LearnedModels, BadWeightFilesAreOneLineErrorsNamingTheFile) {
  const std::string dir = testing::scratch_dir("bad-models");
  const std::string missing = dir + "/missing.pt";
  std::string e = error_of([&] { LearnedMapper(missing, 1); });
  EXPECT_EQ(e, missing + ": no such model file");

  const std::string garbage = dir + "/garbage.pt";
  std::ofstream(garbage) << "not a model";
  e = error_of([&] { LearnedMapper(garbage, 1); });
  EXPECT_EQ(e.rfind(garbage + ": not an unscene model file", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);

  nets::PointConfig pc;
  pc.width = 8;
  nets::PointNet point(pc);
  const std::string point_path = dir + "/point.pt";
  nets::save_point(point, point_path);
  e = error_of([&] { LearnedMapper(point_path, 1); });
  EXPECT_EQ(e, point_path + ": is a point model, not a mapper model");

  // A file whose config and weights disagree.
  nets::MapperNet small(small_mapper("lstm"));
  torch::serialize::OutputArchive archive;
  archive.write("kind", c10::IValue(std::string("mapper")));
  archive.write("config",
                c10::IValue(std::string(
                    R"({"variant":"lstm","width":8,"feature":32,"fuse":32,"hidden":64})")));
  for (const auto& p : small->named_parameters()) {
    std::string key = p.key();
    for (char& ch : key)
      if (ch == '.') ch = '~';
    archive.write(key, p.value().detach());
  }
  const std::string mismatched = dir + "/mismatched.pt";
  archive.save_to(mismatched);
  e = error_of([&] { nets::load_mapper(mismatched); });
  EXPECT_EQ(e.rfind(mismatched + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("has shape"), std::string::npos) << e;

  // A point model of the MLP days (its config records no architecture) is refused.
  torch::serialize::OutputArchive old_point;
  old_point.write("kind", c10::IValue(std::string("point")));
  old_point.write(
      "config",
      c10::IValue(std::string(R"({"variant":"maps","width":16,"feature":256,"hidden":256})")));
  const std::string old_path = dir + "/old-point.pt";
  old_point.save_to(old_path);
  e = error_of([&] { LearnedPointPredictor predictor(old_path); });
  EXPECT_EQ(
      e, old_path + ": was written by an older point predictor; retrain with unscene train point");

  // A preset whose models directory lacks its files fails before any episode.
  AgentOptions options("mapgen+pointpred+pointnav", "planner");
  options.models_dir = dir;
  e = error_of([&] { check_agent_options(options); });
  EXPECT_EQ(e, dir + "/mapper-lstm.pt: no such model file");
}

// The weights in assets/models load for every preset, and stay small, each with its card.
TEST(ShippedWeights, EveryPresetLoadsThemAndTheyStayUnderTwentyMegabytes) {
  for (const std::string& preset : preset_names()) {
    SCOPED_TRACE(preset);
    EXPECT_NO_THROW(check_agent_options({preset, "planner"}));
    if (preset_uses_navigator(preset)) {
      EXPECT_NO_THROW(check_agent_options({preset, "policy"}));
    }
  }
  uintmax_t bytes = 0;
  for (const auto& entry : fs::directory_iterator(default_models_dir())) {
    if (entry.path().extension() != ".pt") continue;
    bytes += entry.file_size();
    EXPECT_TRUE(fs::exists(fs::path(entry.path()).replace_extension(".md"))) << entry.path();
  }
  EXPECT_GT(bytes, 0u);
  EXPECT_LT(bytes, 20u * 1000 * 1000);
}

}  // namespace
}  // namespace unscene

// Issue 15, section 4 (fuzz_model_header): a config integer beyond int was undefined
// behaviour in get<int>() (UBSan: 9.22337e+20 is outside the range of type 'int').
namespace unscene {
namespace {

TEST(ModelHeader, AConfigIntegerOutOfRangeIsAnErrorNamingTheFile) {
  // The fuzzer's input, tests/fuzz/regressions/model_header/width-beyond-int.header.
  const nlohmann::json j = model_file::parse_header(
      "mapper",
      R"({"feature":256,"fuse":512,"hidden":256,"vanar":"itlstm","width":922337203685477580816})",
      "mapper", "m.pt");
  for (const char* width : {"922337203685477580816", "1e21", "2147483648", "-2147483649", "2.5"}) {
    const nlohmann::json config = nlohmann::json::parse(std::string("{\"width\":") + width + "}");
    try {
      model_file::field<int>(config, "width", 24, "m.pt");
      ADD_FAILURE() << width << " was read as an int";
    } catch (const Error& e) {
      EXPECT_STREQ(e.what(),
                   "m.pt: model config field 'width' must be an integer in "
                   "[-2147483648, 2147483647]")
          << width;
    }
  }
  EXPECT_THROW(model_file::field<int>(j, "width", 24, "m.pt"), Error);
  EXPECT_EQ(model_file::field<int>(j, "hidden", 0, "m.pt"), 256);
  EXPECT_EQ(model_file::field<int>(nlohmann::json::parse(R"({"w":-7})"), "w", 0, "m.pt"), -7);
  EXPECT_EQ(model_file::field<int>(j, "absent", 24, "m.pt"), 24);
  EXPECT_THROW(model_file::parse_header("mapper", "[1, 2]", "", "m.pt"), Error);
  EXPECT_THROW(model_file::parse_header("point", "{}", "mapper", "m.pt"), Error);
}

}  // namespace
}  // namespace unscene
