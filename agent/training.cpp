#include "agent/training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <numeric>

#include "agent/evidence_map.h"
#include "agent/model_file.h"
#include "agent/nets.h"
#include "sim/episode_frame.h"
#include "sim/error.h"
#include "sim/random.h"

namespace unscene {
namespace {

constexpr int kCells = kCropCells;
constexpr int kImage = kModelImageSize;

// The data as tensors: every step of every trajectory, in order.
struct Tensors {
  torch::Tensor rgb;       // [N, 3, 64, 64] uint8
  torch::Tensor crops;     // [N, 5, 64, 64] uint8
  torch::Tensor actions;   // [N] long, -1 for none
  torch::Tensor targets;   // [N] long
  torch::Tensor points;    // [N, 2] float: the label in the agent's frame / kPointScale
  torch::Tensor goals;     // [N, 2] float: P_GT in the agent's frame, metres
  torch::Tensor reach;     // [N] float: distance to P_GT, metres
  torch::Tensor maps;      // [N, 3, 64, 64] uint8: the recorded maps, if the data has them
  torch::Tensor poses;     // [N, 3] float: GPS x, y and compass
  torch::Tensor geometry;  // [N, 64, 64] uint8: the view's cells in the crop, if the data has them
  torch::Tensor colour;    // [N, 6, 64, 64] uint8: their colours
  std::vector<int64_t> first;   // per trajectory, its first step's index
  std::vector<int64_t> length;  // per trajectory, its step count
};

// `label` is the point a point predictor learns: "goal" (P_GT) or "aim" (the aim point).
Tensors to_tensors(const TrainingData& data, const std::string& label = "goal") {
  const int64_t n = static_cast<int64_t>(data.step_count());
  Tensors t;
  t.rgb = torch::empty({n, kImage, kImage, 3}, torch::kUInt8);
  t.crops = torch::empty({n, kNumTargetTypes, kCells, kCells}, torch::kUInt8);
  t.actions = torch::empty({n}, torch::kLong);
  t.targets = torch::empty({n}, torch::kLong);
  t.points = torch::empty({n, 2}, torch::kFloat);
  t.goals = torch::empty({n, 2}, torch::kFloat);
  t.reach = torch::empty({n}, torch::kFloat);
  if (data.has_maps) t.maps = torch::empty({n, 3, kCells, kCells}, torch::kUInt8);
  t.poses = torch::empty({n, 3}, torch::kFloat);
  if (data.has_geometry) {
    t.geometry = torch::empty({n, kCells, kCells}, torch::kUInt8);
    t.colour = torch::empty({n, kViewColourChannels, kCells, kCells}, torch::kUInt8);
  }
  uint8_t* rgb = t.rgb.data_ptr<uint8_t>();
  uint8_t* crops = t.crops.data_ptr<uint8_t>();
  uint8_t* maps = data.has_maps ? t.maps.data_ptr<uint8_t>() : nullptr;
  int64_t i = 0;
  for (const Trajectory& traj : data.trajectories) {
    t.first.push_back(i);
    t.length.push_back(static_cast<int64_t>(traj.steps.size()));
    for (const TrainingStep& s : traj.steps) {
      std::copy(s.rgb.begin(), s.rgb.end(), rgb + i * kImage * kImage * 3);
      for (int r = 0; r < kNumTargetTypes; ++r)
        std::copy(s.crops[r].begin(), s.crops[r].end(),
                  crops + (i * kNumTargetTypes + r) * kCells * kCells);
      t.actions[i] = s.previous_action;
      t.targets[i] = index_of(traj.target);
      if (maps) std::copy(s.maps.begin(), s.maps.end(), maps + i * 3 * kCells * kCells);
      if (data.has_geometry) {
        std::copy(s.geometry.begin(), s.geometry.end(),
                  t.geometry.data_ptr<uint8_t>() + i * kCells * kCells);
        std::copy(s.colour.begin(), s.colour.end(),
                  t.colour.data_ptr<uint8_t>() + i * kViewColourChannels * kCells * kCells);
      }
      t.poses[i][0] = static_cast<float>(s.gps.x());
      t.poses[i][1] = static_cast<float>(s.gps.y());
      t.poses[i][2] = static_cast<float>(s.compass);
      const Eigen::Vector2d goal = to_agent_frame(s.gps, s.compass, traj.goal_at(s));
      const Eigen::Vector2d point =
          label == "aim" ? to_agent_frame(s.gps, s.compass, traj.aim_at(s)) : goal;
      t.points[i][0] = static_cast<float>(point.x() / nets::kPointScale);
      t.points[i][1] = static_cast<float>(point.y() / nets::kPointScale);
      t.goals[i][0] = static_cast<float>(goal.x());
      t.goals[i][1] = static_cast<float>(goal.y());
      t.reach[i] = static_cast<float>(goal.norm());
      ++i;
    }
  }
  t.rgb = t.rgb.permute({0, 3, 1, 2}).contiguous();
  return t;
}

torch::Tensor as_input(const torch::Tensor& rgb) { return rgb.to(torch::kFloat).div(255); }

// Accumulates the confusion of predicted and true classes.
struct Confusion {
  MapConfusion count{};
  void add(const torch::Tensor& predicted, const torch::Tensor& truth) {
    const torch::Tensor index = (truth.to(torch::kLong) * 3 + predicted.to(torch::kLong)).flatten();
    const torch::Tensor bins = torch::bincount(index, {}, 9);
    for (int i = 0; i < 9; ++i) count[i / 3][i % 3] += static_cast<double>(bins[i].item<int64_t>());
  }
  MapMetrics metrics() const { return map_metrics(count); }
};

// Batches of trajectory indices: shuffled, then sorted by length within groups of 8
// batches so that a batch's episodes are of similar length.
std::vector<std::vector<int>> episode_batches(const Tensors& t, int batch, Rng& rng) {
  std::vector<int> order(t.length.size());
  std::iota(order.begin(), order.end(), 0);
  for (size_t i = order.size(); i > 1; --i)
    std::swap(order[i - 1], order[rng.uniform_int(0, static_cast<int>(i) - 1)]);
  const size_t group = static_cast<size_t>(batch) * 8;
  for (size_t g = 0; g < order.size(); g += group) {
    const auto end = order.begin() + std::min(order.size(), g + group);
    std::sort(order.begin() + g, end, [&](int a, int b) { return t.length[a] < t.length[b]; });
  }
  std::vector<std::vector<int>> batches;
  for (size_t i = 0; i < order.size(); i += batch)
    batches.emplace_back(order.begin() + i, order.begin() + std::min(order.size(), i + batch));
  for (size_t i = batches.size(); i > 1; --i)
    std::swap(batches[i - 1], batches[rng.uniform_int(0, static_cast<int>(i) - 1)]);
  return batches;
}

// One batch of episodes, padded to the longest: per time step, the step indices (the last
// step repeated past an episode's end) and whether the step is real.
struct EpisodeBatch {
  int64_t steps = 0;
  torch::Tensor index;  // [T, B] long
  torch::Tensor valid;  // [T, B] float
};

EpisodeBatch make_batch(const Tensors& t, const std::vector<int>& episodes) {
  EpisodeBatch b;
  for (int e : episodes) b.steps = std::max(b.steps, t.length[e]);
  const int64_t n = static_cast<int64_t>(episodes.size());
  b.index = torch::empty({b.steps, n}, torch::kLong);
  b.valid = torch::empty({b.steps, n}, torch::kFloat);
  for (int64_t s = 0; s < b.steps; ++s)
    for (int64_t j = 0; j < n; ++j) {
      const int e = episodes[j];
      b.index[s][j] = t.first[e] + std::min(s, t.length[e] - 1);
      b.valid[s][j] = s < t.length[e] ? 1.0f : 0.0f;
    }
  return b;
}

// The mapper's map input at a step from its output at the step before (probabilities
// [B, 15, 64, 64]), made at poses `from` [B, 3]: an aligned mapper reads it warped into the
// crop of this step's poses `to`.
torch::Tensor carried_maps(const nets::MapperNet& net, const torch::Tensor& maps,
                           const torch::Tensor& from, const torch::Tensor& to) {
  return net->config.aligned ? nets::warp_maps(maps, from, to) : maps;
}

// The aligned mapper's view input at steps `index`; undefined for data without it.
torch::Tensor step_view(const Tensors& t, const torch::Tensor& index) {
  if (!t.geometry.defined()) return {};
  return nets::view_input(t.geometry.index_select(0, index), t.colour.index_select(0, index));
}

// Runs the mapper over a batch of episodes. With `teacher` > 0 the previous-map input is
// the ground truth with that probability (scheduled sampling); the first step gets
// first_maps. Returns the summed masked loss and, if `confusion`, accumulates it. With a
// `window` of k > 0 steps (truncated backpropagation through time), `update` receives each
// k steps' summed loss and their count of real steps, and the LSTM state is cut from the
// graph after it; the returned loss is then detached.
torch::Tensor run_mapper(nets::MapperNet& net, const Tensors& t, const EpisodeBatch& b,
                         double teacher, torch::Generator& generator, Confusion* confusion,
                         int window = 0,
                         const std::function<void(torch::Tensor, double)>& update = {}) {
  const int64_t n = b.index.size(1);
  require(!net->config.aligned || t.geometry.defined(),
          "the aligned mapper needs data of format 3, with each view's geometry: collect it "
          "again with `unscene train collect`");
  const torch::Tensor crops_all = t.crops.index_select(0, b.index.flatten())
                                      .to(torch::kLong)
                                      .view({b.steps, n, kNumTargetTypes, kCells, kCells});
  nets::LstmState state;
  torch::Tensor input = nets::first_maps(net->config, static_cast<int>(n), generator);
  torch::Tensor total = torch::zeros({});
  for (int64_t w0 = 0; w0<b.steps; w0 += window> 0 ? window : b.steps) {
    const int64_t w1 = window > 0 ? std::min(b.steps, w0 + window) : b.steps;
    const torch::Tensor flat = b.index.slice(0, w0, w1).flatten();
    const torch::Tensor features =
        net->encode_images(as_input(t.rgb.index_select(0, flat))).view({w1 - w0, n, -1});
    torch::Tensor loss = torch::zeros({});
    for (int64_t s = w0; s < w1; ++s) {
      const torch::Tensor index = b.index[s];
      const torch::Tensor& crops = crops_all[s];
      const torch::Tensor logits = net->step(features[s - w0], t.actions.index_select(0, index),
                                             input, step_view(t, index), state);
      const torch::Tensor ce = torch::nn::functional::cross_entropy(
          logits.transpose(1, 2), crops,
          torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kNone));  // [B,5,64,64]
      // Summed over room types, averaged over cells.
      loss = loss + (ce.sum(1).mean({1, 2}) * b.valid[s]).sum();
      if (confusion) {
        const torch::Tensor real = b.valid[s].gt(0);
        confusion->add(logits.argmax(2).index({real}), crops.index({real}));
      }
      if (!net->config.uses_maps() || s + 1 == b.steps) continue;
      torch::Tensor previous =
          torch::softmax(logits, 2).detach().view({n, kNumTargetTypes * 3, kCells, kCells});
      if (teacher > 0) {
        const torch::Tensor truth = nets::one_hot_maps(crops);
        const torch::Tensor use_truth =
            torch::rand({n, 1, 1, 1}, generator).lt(teacher).to(torch::kFloat);
        previous = use_truth * truth + (1 - use_truth) * previous;
      }
      input = carried_maps(net, previous, t.poses.index_select(0, index),
                           t.poses.index_select(0, b.index[s + 1]));
    }
    if (update) {
      update(loss, b.valid.slice(0, w0, w1).sum().item<double>());
      loss = loss.detach();
      if (state.h.defined()) state = {state.h.detach(), state.c.detach()};
    }
    total = total + loss;
  }
  return total;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string checkpoint_path(const TrainSettings& s) { return s.out + ".ckpt"; }

void check_settings(const TrainSettings& s, const TrainingData& train, const TrainingData& val) {
  require(!s.out.empty(), "--out is required");
  require(s.epochs >= 1 && s.epochs <= 10000, "--epochs must be in [1, 10000]");
  require(s.batch >= 1 && s.batch <= 4096, "--batch must be in [1, 4096]");
  require(s.learning_rate > 0 && s.learning_rate < 1, "--lr must be in (0, 1)");
  require(!train.trajectories.empty(), "the training data holds no trajectories");
  require(!val.trajectories.empty(), "the validation data holds no trajectories");
}

}  // namespace

MapMetrics map_metrics(const MapConfusion& count) {
  MapMetrics m;
  double iou = 0;
  for (int c = 0; c < 3; ++c) {
    double row = 0, col = 0;
    for (int k = 0; k < 3; ++k) row += count[c][k], col += count[k][c];
    const double tp = count[c][c];
    m.class_iou[c] = row + col - tp > 0 ? 100 * tp / (row + col - tp) : 0;
    iou += m.class_iou[c] / 100;
    m.class_accuracy[c] = row > 0 ? 100 * tp / row : 0;
    m.cells += static_cast<size_t>(row);
  }
  m.miou = 100 * iou / 3;
  m.mean_accuracy = (m.class_accuracy[0] + m.class_accuracy[1] + m.class_accuracy[2]) / 3;
  return m;
}

void RoomHereCounts::into(MapMetrics& m) const {
  const double said = true_positive + false_positive, truly = true_positive + false_negative;
  m.here_precision = said > 0 ? 100 * true_positive / said : 0;
  m.here_recall = truly > 0 ? 100 * true_positive / truly : 0;
}

EpochReport train_mapper(const TrainingData& train_data, const TrainingData& val_data,
                         const MapperTrainSettings& s, const TrainHooks& hooks) {
  check_settings(s, train_data, val_data);
  require(s.teacher_forcing >= 0 && s.teacher_forcing <= 1, "--teacher-forcing must be in [0, 1]");
  torch::set_num_threads(s.threads);
  torch::manual_seed(s.seed);
  nets::MapperConfig config;
  config.variant = s.variant;
  config.width = s.width;
  config.feature = s.feature;
  config.fuse = s.fuse;
  config.hidden = s.hidden;
  config.aligned = s.aligned;
  nets::MapperNet net(config);
  const Tensors train = to_tensors(train_data), val = to_tensors(val_data);
  if (s.prior_init) {
    // The cell prior starts at the log class frequencies (add-one smoothed) of the crops.
    torch::NoGradGuard no_grad;
    const torch::Tensor counts = torch::one_hot(train.crops.to(torch::kLong), 3)
                                     .sum(0)
                                     .permute({0, 3, 1, 2})
                                     .to(torch::kFloat) +
                                 1;  // [5, 3, 64, 64]
    net->cell_prior.copy_(
        (counts / counts.sum(1, true)).log().reshape({kNumTargetTypes * 3, kCells, kCells}));
  }
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(s.learning_rate));
  int done = 0;
  if (s.resume && std::filesystem::exists(checkpoint_path(s)))
    done = model_file::load_checkpoint(*net, optimizer, checkpoint_path(s));
  EpochReport report;
  for (int epoch = done + 1; epoch <= s.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    Rng rng(mix64(s.seed * 1000003 + static_cast<uint64_t>(epoch)));
    torch::Generator generator = at::detail::createCPUGenerator(rng.next());
    net->train();
    double loss_sum = 0, steps = 0, samples = 0;
    const auto batches = episode_batches(train, s.batch, rng);
    for (const auto& episodes : batches) {
      const EpisodeBatch b = make_batch(train, episodes);
      const auto update = [&](torch::Tensor loss, double count) {
        optimizer.zero_grad();
        (loss / count).backward();
        optimizer.step();
      };
      const torch::Tensor loss =
          run_mapper(net, train, b, s.teacher_forcing, generator, nullptr,
                     s.window > 0 ? s.window : static_cast<int>(b.steps), update);
      const double count = b.valid.sum().item<double>();
      loss_sum += loss.item<double>();
      steps += count;
      samples += count;
      if (hooks.progress) hooks.progress(static_cast<size_t>(samples), train_data.step_count());
    }
    report = {};
    report.epoch = epoch;
    report.epochs = s.epochs;
    report.train_loss = loss_sum / steps;
    report.samples_per_second = samples / seconds_since(start);
    // Validation as at inference: no ground truth fed back.
    {
      torch::NoGradGuard no_grad;
      net->eval();
      Confusion confusion;
      double val_loss = 0, val_steps = 0;
      torch::Generator val_generator = at::detail::createCPUGenerator(s.seed);
      std::vector<int> all(val.length.size());
      std::iota(all.begin(), all.end(), 0);
      for (size_t i = 0; i < all.size(); i += 16) {
        const std::vector<int> episodes(all.begin() + i,
                                        all.begin() + std::min(all.size(), i + 16));
        const EpisodeBatch b = make_batch(val, episodes);
        val_loss += run_mapper(net, val, b, 0, val_generator, &confusion).item<double>();
        val_steps += b.valid.sum().item<double>();
      }
      report.val_loss = val_loss / val_steps;
      report.map = confusion.metrics();
    }
    report.seconds = seconds_since(start);
    nets::save_mapper(net, s.out);
    model_file::save_checkpoint(*net, optimizer, epoch, checkpoint_path(s));
    if (hooks.epoch_done) hooks.epoch_done(report);
  }
  if (done >= s.epochs) report.epoch = done;
  return report;
}

MapMetrics evaluate_mapper(const std::string& model, const TrainingData& data, uint64_t seed) {
  nets::MapperNet net = nets::load_mapper(model);
  torch::NoGradGuard no_grad;
  const Tensors t = to_tensors(data);
  Confusion confusion;
  torch::Generator generator = at::detail::createCPUGenerator(seed);
  std::vector<int> all(t.length.size());
  std::iota(all.begin(), all.end(), 0);
  for (size_t i = 0; i < all.size(); i += 16) {
    const std::vector<int> episodes(all.begin() + i, all.begin() + std::min(all.size(), i + 16));
    run_mapper(net, t, make_batch(t, episodes), 0, generator, &confusion);
  }
  return confusion.metrics();
}

MapMetrics evaluate_frequency_prior(const TrainingData& train_data, const TrainingData& val_data) {
  require(!train_data.trajectories.empty() && !val_data.trajectories.empty(),
          "the frequency prior needs training and validation data");
  const Tensors train = to_tensors(train_data), val = to_tensors(val_data);
  // Counts per type, cell and class -> the most frequent class per type and cell.
  const torch::Tensor counts =
      torch::one_hot(train.crops.to(torch::kLong), 3).sum(0);  // [5, 64, 64, 3]
  const torch::Tensor prior = counts.argmax(3);                // [5, 64, 64]
  Confusion confusion;
  const int64_t n = val.crops.size(0);
  for (int64_t i = 0; i < n; i += 512) {
    const torch::Tensor truth = val.crops.slice(0, i, std::min(n, i + 512));
    confusion.add(prior.unsqueeze(0).expand(truth.sizes()), truth);
  }
  return confusion.metrics();
}

namespace {

// The target type's crop of each step, one-hot: [B, 3, 64, 64].
torch::Tensor target_crops_one_hot(const Tensors& t, const torch::Tensor& index) {
  const torch::Tensor crops =
      t.crops.index({index, t.targets.index_select(0, index)});  // [B, 64, 64]
  return torch::one_hot(crops.to(torch::kLong), 3).permute({0, 3, 1, 2}).to(torch::kFloat);
}

// The maps a point predictor learns from, per step, the target type's three channels:
// [N, 3, 64, 64] uint8 probabilities scaled to 255 from the mapper for "predicted", from the
// data for "recorded"; undefined for "gt" (one-hot crops built per batch) and "none".
torch::Tensor point_input_maps(const PointTrainSettings& s, const Tensors& t) {
  const int64_t n = t.crops.size(0);
  if (s.maps == "recorded") return t.maps;
  if (s.maps != "predicted") return {};
  nets::MapperNet mapper = nets::load_mapper(s.mapper);
  require(!mapper->config.aligned || t.geometry.defined(),
          s.mapper +
              ": an aligned mapper needs data of format 3, with each view's geometry: "
              "collect it again with `unscene train collect`");
  torch::NoGradGuard no_grad;
  torch::Tensor out = torch::empty({n, 3, kCells, kCells}, torch::kUInt8);
  torch::Generator generator = at::detail::createCPUGenerator(s.seed);
  for (size_t e = 0; e < t.length.size(); ++e) {
    nets::LstmState state;
    torch::Tensor input = nets::first_maps(mapper->config, 1, generator);
    const torch::Tensor rgb = as_input(t.rgb.slice(0, t.first[e], t.first[e] + t.length[e]));
    const torch::Tensor features = mapper->encode_images(rgb);
    for (int64_t k = 0; k < t.length[e]; ++k) {
      const int64_t i = t.first[e] + k;
      const torch::Tensor index = torch::full({1}, i, torch::kLong);
      const torch::Tensor logits =
          mapper->step(features.slice(0, k, k + 1), t.actions.slice(0, i, i + 1), input,
                       step_view(t, index), state);
      const torch::Tensor maps =
          torch::softmax(logits, 2).view({1, kNumTargetTypes * 3, kCells, kCells});
      out[i] = nets::target_maps(maps, t.targets.slice(0, i, i + 1))[0].mul(255).round().to(
          torch::kUInt8);
      if (k + 1 < t.length[e])
        input =
            carried_maps(mapper, maps, t.poses.slice(0, i, i + 1), t.poses.slice(0, i + 1, i + 2));
    }
  }
  return out;
}

torch::Tensor batch_maps(const PointTrainSettings& s, const Tensors& t, const torch::Tensor& stored,
                         const torch::Tensor& index) {
  if (s.maps == "none") return {};
  if (s.maps == "gt") return target_crops_one_hot(t, index);
  return stored.index_select(0, index).to(torch::kFloat).div(255);
}

// The outermost cell centres' distance from the agent, ahead or right, metres.
constexpr double kCell = 2 * nets::kPointScale / kCells;
constexpr double kCropLimit = (kCells / 2.0 - 0.5) * kCell;

// The loss of heatmap logits [B, 64 * 64] for points (ahead, right) metres [B, 2].
// P_GT can lie outside the 26 m crop (episodes reach 45 m), where no cell can hold it: the
// target is then the point of the crop nearest to it, which for a square crop is the point
// clamped to it per coordinate. Two terms: a cross-entropy against a Gaussian (sigma one
// cell) around that point, which lets the heatmap keep several candidate rooms apart, and
// an L1 term on the heatmap's mean, which alone says that a prediction 5 m off is worse
// than one 1 m off: in units of half a crop, or, given `reach` [B], in units of the distance
// from the agent to P_GT (at least 1 m), as the relative error weighs a step.
torch::Tensor heatmap_loss(const torch::Tensor& logits, const torch::Tensor& points,
                           const torch::Tensor& reach = {}) {
  const torch::Tensor clamped = points.clamp(-kCropLimit, kCropLimit);
  const torch::Tensor cells = nets::crop_cell_points();  // [4096, 2]
  const torch::Tensor d2 =
      (cells.unsqueeze(0) - clamped.unsqueeze(1)).pow(2).sum(2) / (kCell * kCell);
  const torch::Tensor target = torch::softmax(-0.5 * d2, 1);
  const torch::Tensor ce = -(target * torch::log_softmax(logits, 1)).sum(1);
  const torch::Tensor l1 = (nets::mean_points(logits) - clamped).abs().sum(1);
  return (ce + (reach.defined() ? l1 / reach.clamp_min(1) : l1 / nets::kPointScale)).mean();
}

// Accumulates point errors against the unclamped P_GT.
struct PointErrors {
  double error = 0, relative = 0;
  int64_t samples = 0;
  void add(const torch::Tensor& predicted, const torch::Tensor& truth, const torch::Tensor& reach) {
    const torch::Tensor metres = (predicted - truth).norm(2, 1);
    error += metres.sum().item<double>();
    relative += (metres / reach.clamp_min(1)).sum().item<double>();
    samples += predicted.size(0);
  }
  PointMetrics metrics() const {
    PointMetrics m;
    m.error_m = error / static_cast<double>(samples);
    m.relative_error = 100 * relative / static_cast<double>(samples);
    m.samples = static_cast<size_t>(samples);
    return m;
  }
};

}  // namespace

EpochReport train_point(const TrainingData& train_data, const TrainingData& val_data,
                        const PointTrainSettings& s, const TrainHooks& hooks) {
  check_settings(s, train_data, val_data);
  require(s.maps == "predicted" || s.maps == "recorded" || s.maps == "gt" || s.maps == "none",
          "--maps must be predicted, recorded, gt or none, not '" + s.maps + "'");
  require(s.maps != "predicted" || !s.mapper.empty(), "--maps predicted needs --mapper MODEL");
  require(s.maps != "recorded" || (train_data.has_maps && val_data.has_maps),
          "--maps recorded needs data collected with `train collect --mapper`");
  require(s.label == "aim" || s.label == "goal",
          "--label must be aim or goal, not '" + s.label + "'");
  require(s.decode == "auto" || nets::is_point_decoding(s.decode),
          "--decode must be auto, argmax, mean or median, not '" + s.decode + "'");
  require(s.width >= 1 && s.width <= 1024, "--width must be in [1, 1024]");
  require(s.image_features >= -1 && s.image_features <= 256,
          "--image-features must be in [-1, 256]");
  torch::set_num_threads(s.threads);
  torch::manual_seed(s.seed);
  nets::PointConfig config;
  config.variant = s.maps == "none" ? "nomaps" : "maps";
  config.width = s.width;
  config.image_features = s.resolved_image_features();
  if (s.decode != "auto") config.decode = s.decode;
  nets::PointNet net(config);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(s.learning_rate));
  int done = 0;
  // The model file holds the epoch with the lowest validation relative error (the heatmap
  // overfits 12,090 steps within a few epochs); the checkpoint holds the last epoch and
  // which epoch was best.
  double best = std::numeric_limits<double>::infinity();
  int best_epoch = 0;
  if (s.resume && std::filesystem::exists(checkpoint_path(s))) {
    std::string extra;
    done = model_file::load_checkpoint(*net, optimizer, checkpoint_path(s), &extra);
    if (!extra.empty() && std::sscanf(extra.c_str(), "%lf %d", &best, &best_epoch) != 2)
      throw Error(checkpoint_path(s) + ": unreadable best-epoch record '" + extra + "'");
  }
  const Tensors train = to_tensors(train_data, s.label), val = to_tensors(val_data, s.label);
  const torch::Tensor train_maps = point_input_maps(s, train), val_maps = point_input_maps(s, val);
  const int64_t n = train.rgb.size(0);
  // The validation metrics, and the decoding (for "auto") the saved model uses.
  auto validate = [&](nets::PointNet& net, EpochReport& report) {
    torch::NoGradGuard no_grad;
    net->eval();
    const int64_t m = val.rgb.size(0);
    double loss = 0;
    std::vector<PointErrors> by_decode(nets::kPointDecodings.size());
    for (int64_t i = 0; i < m; i += 256) {
      const torch::Tensor index = torch::arange(i, std::min(m, i + 256));
      const torch::Tensor logits =
          net->forward(as_input(val.rgb.index_select(0, index)),
                       batch_maps(s, val, val_maps, index), val.targets.index_select(0, index));
      // The loss against the label, the errors against P_GT (the paper's metric).
      const torch::Tensor label = val.points.index_select(0, index) * nets::kPointScale;
      const torch::Tensor truth = val.goals.index_select(0, index);
      const torch::Tensor reach = val.reach.index_select(0, index);
      loss +=
          heatmap_loss(logits, label, s.relative_loss ? reach : torch::Tensor()).item<double>() *
          static_cast<double>(index.size(0));
      for (size_t d = 0; d < by_decode.size(); ++d)
        by_decode[d].add(nets::decode_points(logits, nets::kPointDecodings[d]), truth, reach);
    }
    report.val_loss = loss / static_cast<double>(m);
    report.point_by_decode.clear();
    for (size_t d = 0; d < by_decode.size(); ++d)
      report.point_by_decode.emplace_back(nets::kPointDecodings[d], by_decode[d].metrics());
    if (s.decode == "auto")
      net->config.decode =
          std::min_element(report.point_by_decode.begin(), report.point_by_decode.end(),
                           [](const auto& a, const auto& b) {
                             return a.second.relative_error < b.second.relative_error;
                           })
              ->first;
    report.point_decode = net->config.decode;
    for (const auto& [decode, metrics] : report.point_by_decode)
      if (decode == report.point_decode) report.point = metrics;
  };
  const auto run_start = std::chrono::steady_clock::now();
  double last_epoch_seconds = 0;
  EpochReport report;
  for (int epoch = done + 1; epoch <= s.epochs; ++epoch) {
    // Within the time budget, an epoch starts only if one as long as the last would end in it.
    if (s.max_minutes > 0 && epoch > done + 1 &&
        seconds_since(run_start) + last_epoch_seconds > 60 * s.max_minutes)
      break;
    const auto start = std::chrono::steady_clock::now();
    torch::Generator generator =
        at::detail::createCPUGenerator(mix64(s.seed * 1000003 + static_cast<uint64_t>(epoch)));
    const torch::Tensor order = torch::randperm(n, generator);
    net->train();
    double loss_sum = 0;
    for (int64_t i = 0; i < n; i += s.batch) {
      const torch::Tensor index = order.slice(0, i, std::min(n, i + s.batch));
      torch::Tensor rgb = as_input(train.rgb.index_select(0, index));
      torch::Tensor maps = batch_maps(s, train, train_maps, index);
      torch::Tensor points = train.points.index_select(0, index) * nets::kPointScale;
      if (s.mirror) {
        // A house seen in a mirror is another plausible house: the crops' columns, the
        // image's columns and the point's right coordinate change sign together.
        const torch::Tensor flip = torch::rand({index.size(0)}, generator).lt(0.5);
        const torch::Tensor f4 = flip.view({-1, 1, 1, 1});
        rgb = torch::where(f4, rgb.flip(3), rgb);
        if (maps.defined()) maps = torch::where(f4, maps.flip(3), maps);
        const torch::Tensor sign = torch::stack(
            {torch::ones({index.size(0)}),
             torch::where(flip, -torch::ones({index.size(0)}), torch::ones({index.size(0)}))},
            1);
        points = points * sign;
      }
      const torch::Tensor logits = net->forward(rgb, maps, train.targets.index_select(0, index));
      const torch::Tensor loss = heatmap_loss(
          logits, points, s.relative_loss ? train.reach.index_select(0, index) : torch::Tensor());
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>() * static_cast<double>(index.size(0));
      if (hooks.progress)
        hooks.progress(static_cast<size_t>(std::min(n, i + s.batch)), static_cast<size_t>(n));
    }
    report = {};
    report.epoch = epoch;
    report.epochs = s.epochs;
    report.train_loss = loss_sum / static_cast<double>(n);
    report.samples_per_second = static_cast<double>(n) / seconds_since(start);
    validate(net, report);
    if (report.point.relative_error < best) {
      best = report.point.relative_error;
      best_epoch = epoch;
      nets::save_point(net, s.out);
    }
    report.best_epoch = best_epoch;
    report.seconds = seconds_since(start);
    char extra[64];
    std::snprintf(extra, sizeof extra, "%.17g %d", best, best_epoch);
    model_file::save_checkpoint(*net, optimizer, epoch, checkpoint_path(s), extra);
    last_epoch_seconds = report.seconds;
    if (hooks.epoch_done) hooks.epoch_done(report);
  }
  // The metrics of the model file itself (the best epoch's, in its stored precision); for
  // a finished run resumed, those of its file.
  EpochReport out;
  out.epoch = report.epoch > 0 ? report.epoch : done;
  out.epochs = s.epochs;
  out.train_loss = report.train_loss;
  out.best_epoch = best_epoch;
  nets::PointNet saved = nets::load_point(s.out);
  validate(saved, out);
  return out;
}

PointMetrics evaluate_nearest_cell_rule(const TrainingData& val_data) {
  require(!val_data.trajectories.empty(), "the nearest-cell rule needs validation data");
  const Tensors val = to_tensors(val_data);
  const torch::Tensor cells = nets::crop_cell_points();  // [4096, 2]
  const torch::Tensor distance = cells.norm(2, 1);       // from the agent, at the centre
  PointErrors errors;
  const int64_t m = val.crops.size(0);
  for (int64_t i = 0; i < m; i += 512) {
    const torch::Tensor index = torch::arange(i, std::min(m, i + 512));
    const torch::Tensor target_cells =
        val.crops.index({index, val.targets.index_select(0, index)}).view({index.size(0), -1});
    const torch::Tensor in_room = target_cells.eq(2);
    const torch::Tensor masked = torch::where(in_room, distance.unsqueeze(0), torch::full({}, 1e9));
    const torch::Tensor nearest = cells.index_select(0, masked.argmin(1));
    const torch::Tensor any = in_room.any(1).unsqueeze(1);
    const torch::Tensor predicted = torch::where(any, nearest, torch::zeros_like(nearest));
    errors.add(predicted, val.goals.index_select(0, index), val.reach.index_select(0, index));
  }
  return errors.metrics();
}

PointMetrics evaluate_belief_rule(const TrainingData& val_data) {
  require(val_data.has_maps, "the belief-map rule needs data with recorded maps");
  const Tensors val = to_tensors(val_data);
  const torch::Tensor cells = nets::crop_cell_points();  // [4096, 2]
  const torch::Tensor distance = cells.norm(2, 1);
  PointErrors errors;
  const int64_t m = val.maps.size(0);
  for (int64_t i = 0; i < m; i += 512) {
    const torch::Tensor index = torch::arange(i, std::min(m, i + 512));
    const torch::Tensor room =
        val.maps.index_select(0, index).select(1, 2).reshape({index.size(0), -1});  // [B, 4096]
    const torch::Tensor likely = room.ge(128);
    const torch::Tensor masked = torch::where(likely, distance.unsqueeze(0), torch::full({}, 1e9));
    const torch::Tensor nearest = cells.index_select(0, masked.argmin(1));
    const torch::Tensor best = cells.index_select(0, room.argmax(1));
    const torch::Tensor predicted = torch::where(likely.any(1).unsqueeze(1), nearest, best);
    errors.add(predicted, val.goals.index_select(0, index), val.reach.index_select(0, index));
  }
  return errors.metrics();
}

PointMetrics evaluate_point_prior(const TrainingData& train_data, const TrainingData& val_data,
                                  const std::string& label) {
  require(!train_data.trajectories.empty() && !val_data.trajectories.empty(),
          "the point prior needs training and validation data");
  const Tensors train = to_tensors(train_data, label), val = to_tensors(val_data, label);
  // The mean label of each target type over the training steps, in the agent's frame.
  const torch::Tensor one_hot = torch::one_hot(train.targets, kNumTargetTypes).to(torch::kFloat);
  const torch::Tensor means = one_hot.t().mm(train.points * nets::kPointScale) /
                              one_hot.sum(0).clamp_min(1).unsqueeze(1);  // [5, 2]
  PointErrors errors;
  errors.add(means.index_select(0, val.targets), val.goals, val.reach);
  return errors.metrics();
}

}  // namespace unscene
