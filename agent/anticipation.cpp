#include "agent/anticipation.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <numeric>

#include "agent/dataset.h"
#include "agent/model_file.h"
#include "agent/nets.h"
#include "agent/presets.h"
#include "sim/env.h"
#include "sim/episode_frame.h"

namespace unscene {
namespace nets {
namespace {

constexpr int kCells = kCropCells;
constexpr int kImage = kModelImageSize;

// Appends a 3x3 convolution, batch norm and ReLU to `s`.
void add_conv(torch::nn::Sequential& s, int in, int out, int stride = 1, int dilation = 1) {
  s->push_back(FastConv2d(torch::nn::Conv2dOptions(in, out, 3)
                              .stride(stride)
                              .padding(dilation)
                              .dilation(dilation)
                              .bias(false)));
  s->push_back(torch::nn::BatchNorm2d(out));
  s->push_back(torch::nn::ReLU());
}

// Layers of (in, out, stride, dilation) as one Sequential.
torch::nn::Sequential convs(std::initializer_list<std::array<int, 4>> layers) {
  torch::nn::Sequential s;
  for (const auto& l : layers) add_conv(s, l[0], l[1], l[2], l[3]);
  return s;
}

// Two channels of cell coordinates in [-1, 1] (rows, then columns), so that convolutions
// know where in the crop or image they are: the agent sits at the crop's centre, the floor
// at the image's bottom.
torch::Tensor with_coordinates(const torch::Tensor& x) {
  const int64_t b = x.size(0), h = x.size(2), w = x.size(3);
  const torch::Tensor rows = torch::linspace(-1, 1, h).view({1, 1, h, 1}).expand({b, 1, h, w});
  const torch::Tensor cols = torch::linspace(-1, 1, w).view({1, 1, 1, w}).expand({b, 1, h, w});
  return torch::cat({x, rows, cols}, 1);
}

torch::Tensor upsampled(const torch::Tensor& x) {
  return torch::nn::functional::interpolate(x, torch::nn::functional::InterpolateFuncOptions()
                                                   .scale_factor(std::vector<double>{2, 2})
                                                   .mode(torch::kBilinear)
                                                   .align_corners(false));
}

}  // namespace

// RGB [B, 3, 64, 64] in [0, 1] (with `depth`, RGB-D [B, 4, 64, 64]: depth tells a corridor
// from a room by the walls' distance) -> evidence class logits [B, 7, 64, 64]: a full-resolution
// layer, then dilated layers at half resolution (a receptive field of most of the image,
// for furniture and floor context), upsampled and joined with the first layer. With
// `context`, the mean of the dilated features over the whole image, through a linear layer,
// is added back at every pixel: what the view shows anywhere (a bed, a stove) informs each
// pixel's room type, as a whole room is one type.
struct SegNetImpl : torch::nn::Module {
  SegNetImpl(int width, bool context, bool depth)
      : width(width), has_context(context), has_depth(depth) {
    const int w = width;
    full = register_module("full", convs({{(depth ? 4 : 3) + 2, w, 1, 1}}));
    this->context = register_module(
        "context",
        convs(
            {{w, 2 * w, 2, 1}, {2 * w, 2 * w, 1, 2}, {2 * w, 2 * w, 1, 4}, {2 * w, 2 * w, 1, 8}}));
    if (context) global = register_module("global", torch::nn::Linear(2 * w, 2 * w));
    join = register_module("join", convs({{3 * w, w, 1, 1}}));
    head =
        register_module("head", FastConv2d(torch::nn::Conv2dOptions(width, kEvidenceClasses, 1)));
    use_channels_last(*this);
  }
  // `image`: RGB-D [B, 4, 64, 64]; a net without depth reads its first three channels.
  torch::Tensor forward(const torch::Tensor& image) {
    const torch::Tensor x = has_depth ? image : image.slice(1, 0, 3);
    const torch::Tensor f = full->forward(channels_last(with_coordinates(x)));
    torch::Tensor c = context->forward(f);
    if (has_context)
      c = c + torch::relu(global->forward(c.mean({2, 3}))).view({c.size(0), c.size(1), 1, 1});
    return head->forward(join->forward(torch::cat({f, upsampled(c)}, 1)));
  }
  int width;
  bool has_context, has_depth;
  torch::nn::Sequential full{nullptr}, context{nullptr}, join{nullptr};
  torch::nn::Linear global{nullptr};
  FastConv2d head{nullptr};
};
TORCH_MODULE(SegNet);

// Evidence crop [B, 9, 64, 64] -> belief logits [B, 5, 3, 64, 64]: a U-Net of three
// down- and up-sampling levels (64 -> 8 cells), skip connections at every level.
struct CompletionNetImpl : torch::nn::Module {
  explicit CompletionNetImpl(int width) : width(width) {
    const int w = width;
    e1 = register_module("e1", convs({{kEvidenceChannels + 2, w, 1, 1}, {w, w, 1, 1}}));
    e2 = register_module("e2", convs({{w, 2 * w, 2, 1}, {2 * w, 2 * w, 1, 1}}));
    e3 = register_module("e3", convs({{2 * w, 4 * w, 2, 1}, {4 * w, 4 * w, 1, 1}}));
    e4 = register_module("e4", convs({{4 * w, 8 * w, 2, 1}, {8 * w, 8 * w, 1, 2}}));
    d3 = register_module("d3", convs({{12 * w, 4 * w, 1, 1}}));
    d2 = register_module("d2", convs({{6 * w, 2 * w, 1, 1}}));
    d1 = register_module("d1", convs({{3 * w, w, 1, 1}}));
    head = register_module("head", FastConv2d(torch::nn::Conv2dOptions(w, kNumTargetTypes * 3, 1)));
    use_channels_last(*this);
  }
  torch::Tensor forward(const torch::Tensor& evidence) {
    const torch::Tensor s1 = e1->forward(channels_last(with_coordinates(evidence)));
    const torch::Tensor s2 = e2->forward(s1);
    const torch::Tensor s3 = e3->forward(s2);
    const torch::Tensor bottom = e4->forward(s3);
    torch::Tensor x = d3->forward(torch::cat({upsampled(bottom), s3}, 1));
    x = d2->forward(torch::cat({upsampled(x), s2}, 1));
    x = d1->forward(torch::cat({upsampled(x), s1}, 1));
    return head->forward(x).contiguous().view({-1, kNumTargetTypes, 3, kCells, kCells});
  }
  int width;
  torch::nn::Sequential e1{nullptr}, e2{nullptr}, e3{nullptr}, e4{nullptr};
  torch::nn::Sequential d3{nullptr}, d2{nullptr}, d1{nullptr};
  FastConv2d head{nullptr};
};
TORCH_MODULE(CompletionNet);

}  // namespace nets

namespace {

using nets::CompletionNet;
using nets::SegNet;

constexpr int kCells = kCropCells;
constexpr int kImage = kModelImageSize;
constexpr char kSegmentationKind[] = "segmentation";
constexpr char kAnticipationKind[] = "anticipation";

struct AnticipationModel {
  SegNet segmenter{nullptr};
  CompletionNet completion{nullptr};
};

SegNet load_segmenter(const std::string& path) {
  torch::serialize::InputArchive archive;
  const nlohmann::json config = model_file::open(path, kSegmentationKind, archive);
  SegNet net(model_file::field<int>(config, "width", 24, path),
             model_file::field<bool>(config, "context", false, path),
             model_file::field<bool>(config, "depth", false, path));
  model_file::load_into(*net, archive, path);
  net->eval();
  return net;
}

AnticipationModel load_anticipation(const std::string& path) {
  torch::serialize::InputArchive archive;
  const nlohmann::json config = model_file::open(path, kAnticipationKind, archive);
  AnticipationModel m;
  m.segmenter = SegNet(model_file::field<int>(config, "segmenter_width", 24, path),
                       model_file::field<bool>(config, "segmenter_context", false, path),
                       model_file::field<bool>(config, "segmenter_depth", false, path));
  m.completion = CompletionNet(model_file::field<int>(config, "width", 16, path));
  model_file::load_into(*m.segmenter, archive, path, "segmenter/");
  model_file::load_into(*m.completion, archive, path, "completion/");
  m.segmenter->eval();
  m.completion->eval();
  return m;
}

// An anticipation model file: both nets and the widths that rebuild them (load_anticipation).
void save_anticipation(const SegNet& segmenter, const CompletionNet& completion,
                       const std::string& path) {
  model_file::save({{"segmenter/", segmenter.ptr().get()}, {"completion/", completion.ptr().get()}},
                   kAnticipationKind,
                   {{"width", completion->width},
                    {"segmenter_width", segmenter->width},
                    {"segmenter_context", segmenter->has_context},
                    {"segmenter_depth", segmenter->has_depth}},
                   path);
}

// One loaded copy of each model file per process, shared read-only by every episode.
AnticipationModel& cached_model(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, AnticipationModel> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = loaded.find(path);
  if (it == loaded.end()) {
    torch::set_num_threads(1);  // episodes run in parallel; each inference on its own thread
    it = loaded.emplace(path, load_anticipation(path)).first;
  }
  return it->second;
}

// Views stored as [N, 64, 64, 4] bytes (RGB, depth) as the segmenter reads them:
// [N, 4, 64, 64] in [0, 1].
torch::Tensor segmenter_input(const torch::Tensor& bytes) {
  return bytes.permute({0, 3, 1, 2}).to(torch::kFloat).div(255);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::vector<int64_t> shuffled(int64_t n, Rng& rng) {
  std::vector<int64_t> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  for (size_t i = order.size(); i > 1; --i)
    std::swap(order[i - 1],
              order[static_cast<size_t>(rng.uniform_int(0, static_cast<int>(i) - 1))]);
  return order;
}

void check_common(const TrainSettings& s, size_t train, size_t val) {
  require(!s.out.empty(), "--out is required");
  require(s.epochs >= 1 && s.epochs <= 10000, "--epochs must be in [1, 10000]");
  require(s.batch >= 1 && s.batch <= 4096, "--batch must be in [1, 4096]");
  require(s.learning_rate > 0 && s.learning_rate < 1, "--lr must be in (0, 1)");
  require(s.threads >= 1 && s.threads <= 64, "--threads must be in [1, 64]");
  require(train > 0, "the training data holds no samples");
  require(val > 0, "the validation data holds no samples");
}

void add_confusion(MapConfusion& count, const torch::Tensor& predicted,
                   const torch::Tensor& truth) {
  const torch::Tensor index = (truth.to(torch::kLong) * 3 + predicted.to(torch::kLong)).flatten();
  const torch::Tensor bins = torch::bincount(index, {}, 9);
  for (int i = 0; i < 9; ++i) count[i / 3][i % 3] += static_cast<double>(bins[i].item<int64_t>());
}

// --- Segmentation data as tensors -----------------------------------------------------

struct SegTensors {
  torch::Tensor image;   // [N, 64, 64, 4] uint8: RGB, depth
  torch::Tensor labels;  // [N, 64, 64] long
};

// 64 x 64 x 3 RGB and 64 x 64 depth bytes into 64 x 64 x 4 RGB-D bytes at `out`.
void interleave_rgbd(const std::vector<uint8_t>& rgb, const std::vector<uint8_t>& depth,
                     uint8_t* out) {
  for (size_t p = 0; p < depth.size(); ++p) {
    std::memcpy(out + 4 * p, rgb.data() + 3 * p, 3);
    out[4 * p + 3] = depth[p];
  }
}

SegTensors seg_tensors(const std::vector<SegmentationSample>& samples) {
  const int64_t n = static_cast<int64_t>(samples.size());
  constexpr size_t kPixels = static_cast<size_t>(kImage) * kImage;
  SegTensors t{torch::empty({n, kImage, kImage, 4}, torch::kUInt8),
               torch::empty({n, kImage, kImage}, torch::kUInt8)};
  for (int64_t i = 0; i < n; ++i) {
    const SegmentationSample& sample = samples[i];
    require(sample.rgb.size() == 3 * kPixels && sample.depth.size() == kPixels &&
                sample.labels.size() == kPixels,
            "a segmentation sample of the wrong size");
    interleave_rgbd(sample.rgb, sample.depth, t.image[i].data_ptr<uint8_t>());
    std::memcpy(t.labels[i].data_ptr<uint8_t>(), sample.labels.data(), kPixels);
  }
  t.labels = t.labels.to(torch::kLong);
  return t;
}

SegmentationMetrics seg_metrics(const torch::Tensor& confusion) {  // [K, K] truth x prediction
  SegmentationMetrics m;
  const torch::Tensor c = confusion.to(torch::kDouble);
  const double total = c.sum().item<double>();
  m.pixel_accuracy = total > 0 ? 100 * c.diag().sum().item<double>() / total : 0;
  double iou = 0;
  int present = 0;
  for (int k = 0; k < kEvidenceClasses; ++k) {
    const double truth = c[k].sum().item<double>();
    if (truth <= 0) continue;
    const double tp = c[k][k].item<double>();
    iou += tp / (truth + c.select(1, k).sum().item<double>() - tp);
    ++present;
  }
  m.mean_iou = present ? 100 * iou / present : 0;
  m.confusion.assign(kEvidenceClasses, std::vector<double>(kEvidenceClasses, 0));
  for (int t = 0; t < kEvidenceClasses; ++t)
    for (int p = 0; p < kEvidenceClasses; ++p) m.confusion[t][p] = c[t][p].item<double>();
  return m;
}

torch::Tensor seg_confusion(const torch::Tensor& predicted, const torch::Tensor& truth) {
  return torch::bincount((truth * kEvidenceClasses + predicted).flatten(), {},
                         kEvidenceClasses * kEvidenceClasses)
      .view({kEvidenceClasses, kEvidenceClasses});
}

// --- Completion data as tensors -------------------------------------------------------

struct CompletionTensors {
  torch::Tensor input;  // [N, 9, 64, 64] uint8
  torch::Tensor crops;  // [N, 5, 64, 64] uint8
};

CompletionTensors completion_tensors(const std::vector<CompletionSample>& samples) {
  const int64_t n = static_cast<int64_t>(samples.size());
  const size_t plane = static_cast<size_t>(kCells) * kCells;
  CompletionTensors t{torch::empty({n, kEvidenceChannels, kCells, kCells}, torch::kUInt8),
                      torch::empty({n, kNumTargetTypes, kCells, kCells}, torch::kUInt8)};
  for (int64_t i = 0; i < n; ++i) {
    const CompletionSample& s = samples[i];
    require(s.input.size() == kEvidenceChannels * plane, "a completion sample of the wrong size");
    std::memcpy(t.input[i].data_ptr<uint8_t>(), s.input.data(), s.input.size());
    for (int r = 0; r < kNumTargetTypes; ++r)
      std::memcpy(t.crops[i][r].data_ptr<uint8_t>(), s.crops[r].data(), plane);
  }
  return t;
}

torch::Tensor as_evidence(const torch::Tensor& input) { return input.to(torch::kFloat).div(255); }

// The most frequent class per type and cell of the training crops [5, 64, 64].
torch::Tensor frequency_prior(const CompletionTensors& train) {
  // Class by class: a one-hot of tens of thousands of crops would take gigabytes.
  std::vector<torch::Tensor> counts;
  for (int k = 0; k < 3; ++k) counts.push_back(train.crops.eq(k).sum(0));
  return torch::stack(counts, 0).argmax(0);  // [5, 64, 64]
}

// The stop check's question for every type of every sample: the mean room-class belief
// `room` [B, 5, 64, 64] of the four cells under the agent, at 0.5 or more, against most of
// them truly the room class.
void add_room_here(RoomHereCounts& counts, const torch::Tensor& room, const torch::Tensor& crops) {
  const int c = kCells / 2;
  auto here = [c](const torch::Tensor& t) {
    return t.slice(2, c - 1, c + 1).slice(3, c - 1, c + 1);
  };
  const torch::Tensor said = here(room).mean({2, 3}).ge(0.5);
  const torch::Tensor truly = here(crops).eq(2).to(torch::kFloat).mean({2, 3}).gt(0.5);
  counts.true_positive += (said & truly).sum().item<double>();
  counts.false_positive += (said & ~truly).sum().item<double>();
  counts.false_negative += (~said & truly).sum().item<double>();
}

// The room-class belief [B, 5, 64, 64] of completion logits.
torch::Tensor room_belief(const torch::Tensor& logits) {
  return torch::softmax(logits, 2).select(2, 2);
}

// The metrics, room here included, of class maps [B, 5, 64, 64] that need no learning.
MapMetrics class_map_metrics(const torch::Tensor& predicted, const torch::Tensor& crops) {
  MapConfusion confusion{};
  add_confusion(confusion, predicted, crops);
  RoomHereCounts here;
  add_room_here(here, predicted.eq(2).to(torch::kFloat), crops);
  MapMetrics metrics = map_metrics(confusion);
  here.into(metrics);
  return metrics;
}

}  // namespace

// --- The mapper -----------------------------------------------------------------------

struct AnticipationMapper::Impl {
  AnticipationModel* model = nullptr;
  EvidenceMap evidence;
  std::vector<float> input;
};

AnticipationMapper::AnticipationMapper(const std::string& path) : impl_(new Impl) {
  impl_->model = &cached_model(path);
}

AnticipationMapper::~AnticipationMapper() = default;

void AnticipationMapper::reset() { impl_->evidence.reset(); }

const std::vector<float>& AnticipationMapper::last_input() const { return impl_->input; }

BeliefMaps AnticipationMapper::update(const Observation& o) {
  c10::InferenceMode inference;
  Impl& m = *impl_;
  require(!o.depth.empty(), "the anticipation mapper needs a depth view");
  const torch::Tensor view = torch::empty({1, kImage, kImage, 4}, torch::kUInt8);
  interleave_rgbd(model_image(o), model_depth(o), view.data_ptr<uint8_t>());
  const torch::Tensor labels =
      m.model->segmenter->forward(segmenter_input(view)).argmax(1).to(torch::kUInt8).contiguous();
  const std::vector<uint8_t> label_bytes(labels.data_ptr<uint8_t>(),
                                         labels.data_ptr<uint8_t>() + kImage * kImage);
  m.evidence.add_view(o.depth, o.width, o.height, label_bytes, kImage, o.gps, o.compass);
  m.input = m.evidence.ego_input(o.gps, o.compass);
  const torch::Tensor x =
      torch::from_blob(m.input.data(), {1, kEvidenceChannels, kCells, kCells}, torch::kFloat);
  const torch::Tensor probability = torch::softmax(m.model->completion->forward(x), 2).contiguous();
  BeliefMaps maps(kCells);
  std::memcpy(maps.probability.data(), probability.data_ptr<float>(),
              maps.probability.size() * sizeof(float));
  return maps;
}

void check_anticipation_model(const std::string& path) { cached_model(path); }

std::vector<std::vector<double>> segmentation_confusion(const std::string& path) {
  torch::serialize::InputArchive archive;
  const nlohmann::json config = model_file::open(path, kSegmentationKind, archive);
  const auto counts =
      model_file::field<std::vector<std::vector<double>>>(config, "val_confusion", {}, path);
  require(counts.size() == kEvidenceClasses,
          path + ": records no validation confusion matrix; retrain it");
  std::vector<std::vector<double>> rows;
  for (const auto& row : counts) {
    require(row.size() == kEvidenceClasses, path + ": a confusion matrix row of the wrong size");
    double total = 0;
    for (double v : row) total += v;
    std::vector<double> p(kEvidenceClasses, 1.0 / kEvidenceClasses);  // a class never seen: uniform
    if (total > 0)
      for (int k = 0; k < kEvidenceClasses; ++k) p[k] = row[k] / total;
    rows.push_back(p);
  }
  return rows;
}

bool is_anticipation_model(const std::string& path) {
  // Asked once per episode: the answer is kept per path.
  static std::mutex mutex;
  static std::map<std::string, bool> known;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = known.find(path);
  if (it == known.end()) {
    torch::serialize::InputArchive archive;
    it = known.emplace(path, model_file::open(path, "", archive).at("kind") == kAnticipationKind)
             .first;
  }
  return it->second;
}

// --- Perception -----------------------------------------------------------------------

std::vector<uint8_t> true_evidence_labels(const House& house, const Pose& pose,
                                          const Observation& o, int n) {
  const ViewGeometry view;
  const double tan_h = std::tan(view.hfov_deg * M_PI / 360.0);
  const double tan_v = tan_h * o.height / o.width;
  const Vec3 forward = pose.forward();
  const Vec3 right(std::cos(pose.yaw), 0, -std::sin(pose.yaw));
  const Vec3 eye = pose.position + Vec3(0, view.sensor_height, 0);
  const TopDownMaps& maps = house.topdown;
  std::vector<uint8_t> labels(static_cast<size_t>(n) * n, kNoRoomEvidence);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int px = (2 * x + 1) * o.width / (2 * n), py = (2 * y + 1) * o.height / (2 * n);
      const float d_norm = o.depth[static_cast<size_t>(py) * o.width + px];
      if (d_norm <= 0 || d_norm >= view.usable_depth) continue;
      const double d = d_norm * view.max_depth;
      const double sx = (2.0 * (px + 0.5) / o.width - 1.0) * tan_h;
      const double sy = (1.0 - 2.0 * (py + 0.5) / o.height) * tan_v;
      Vec3 p = eye + d * (forward + sx * right + Vec3(0, sy, 0));
      Vec2 back(eye.x() - p.x(), eye.z() - p.z());
      if (back.norm() > 1e-6) back = back.normalized() * 0.1;
      const Cell c = maps.grid.world_to_cell(Vec2(p.x() + back.x(), p.z() + back.y()));
      if (!maps.grid.in_bounds(c)) continue;
      const int16_t room = maps.room[maps.grid.index(c)];
      if (room >= 0)
        labels[static_cast<size_t>(y) * n + x] =
            static_cast<uint8_t>(evidence_class(maps.room_types[room]));
    }
  return labels;
}

std::vector<SegmentationSample> record_segmentation(const House& house, const Episode& e,
                                                    Sensors& sensors, int every) {
  Env env(house, &sensors);
  Observation o = env.reset(e);
  auto agent = make_agent({"shortest-path", "oracle"}, env.ground_truth(), 0);
  agent->reset(o);
  std::vector<SegmentationSample> out;
  for (int step = 0; !env.done(); ++step) {
    if (step % every == 0)
      out.push_back({model_image(o), model_depth(o), true_evidence_labels(house, env.pose(), o)});
    o = env.step(agent->act(o));
  }
  return out;
}

std::vector<CompletionSample> record_completion_samples(const House& house, const Episode& e,
                                                        Sensors& sensors, const std::string& model,
                                                        int every) {
  Env env(house, &sensors);
  Observation o = env.reset(e);
  auto agent = make_agent({"shortest-path", "oracle"}, env.ground_truth(), 0);
  agent->reset(o);
  AnticipationMapper mapper(model);
  mapper.reset();
  std::vector<CompletionSample> out;
  for (int step = 0; !env.done(); ++step) {
    mapper.update(o);
    if (step % every == 0) {
      CompletionSample sample;
      const std::vector<float>& input = mapper.last_input();
      sample.input.resize(input.size());
      for (size_t i = 0; i < input.size(); ++i)
        sample.input[i] = static_cast<uint8_t>(std::lround(std::clamp(input[i], 0.f, 1.f) * 255));
      sample.crops = env.ground_truth().ego_crops(env.pose());
      out.push_back(std::move(sample));
    }
    o = env.step(agent->act(o));
  }
  return out;
}

SegmentationMetrics evaluate_segmentation_prior(const std::vector<SegmentationSample>& train,
                                                const std::vector<SegmentationSample>& val) {
  const SegTensors t = seg_tensors(train), v = seg_tensors(val);
  const int64_t majority =
      torch::bincount(t.labels.flatten(), {}, kEvidenceClasses).argmax().item<int64_t>();
  return seg_metrics(seg_confusion(torch::full_like(v.labels, majority), v.labels));
}

namespace {

// A segmentation model file: the net, what rebuilds it (load_segmenter) and its validation
// confusion (segmentation_confusion), as the net itself is built, whatever was asked.
void save_segmenter(SegNet net, const SegmentationMetrics& metrics, const std::string& path) {
  model_file::save(*net, kSegmentationKind,
                   {{"width", net->width},
                    {"context", net->has_context},
                    {"depth", net->has_depth},
                    {"val_confusion", metrics.confusion}},
                   path);
}

}  // namespace

SegmentationMetrics train_segmentation(const std::vector<SegmentationSample>& train_samples,
                                       const std::vector<SegmentationSample>& val_samples,
                                       const SegmentationTrainSettings& s,
                                       const TrainHooks& hooks) {
  check_common(s, train_samples.size(), val_samples.size());
  require(s.width >= 4 && s.width <= 128, "--width must be in [4, 128]");
  torch::set_num_threads(s.threads);
  torch::manual_seed(s.seed);
  SegNet net(s.width, s.context, s.depth);
  const SegTensors train = seg_tensors(train_samples), val = seg_tensors(val_samples);
  // Inverse square-root frequency weights: "no room" and the large rooms dominate the pixels.
  const torch::Tensor frequency =
      torch::bincount(train.labels.flatten(), {}, kEvidenceClasses).to(torch::kFloat) + 1;
  const torch::Tensor weight = (frequency.sum() / frequency).sqrt();
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(s.learning_rate));
  const std::string checkpoint = s.out + ".ckpt";
  int done = 0;
  if (s.resume && std::filesystem::exists(checkpoint))
    done = model_file::load_checkpoint(*net, optimizer, checkpoint);
  SegmentationMetrics metrics;
  const int64_t n = train.image.size(0);
  for (int epoch = done + 1; epoch <= s.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    Rng rng(mix64(s.seed * 1000003 + static_cast<uint64_t>(epoch)));
    const std::vector<int64_t> order = shuffled(n, rng);
    net->train();
    double loss_sum = 0;
    int64_t batches = 0;
    for (int64_t i = 0; i < n; i += s.batch) {
      const torch::Tensor index = torch::tensor(
          std::vector<int64_t>(order.begin() + i, order.begin() + std::min(n, i + s.batch)));
      torch::Tensor image = segmenter_input(train.image.index_select(0, index));
      torch::Tensor labels = train.labels.index_select(0, index);
      if (s.mirror) {
        // Half the views mirrored left to right, labels with them: a room is no other type
        // in a mirror, and the data doubles.
        std::vector<int64_t> flipped;
        for (int64_t k = 0; k < index.size(0); ++k)
          if (rng.uniform() < 0.5) flipped.push_back(k);
        if (!flipped.empty()) {
          const torch::Tensor f = torch::tensor(flipped);
          image.index_copy_(0, f, image.index_select(0, f).flip({3}));
          labels.index_copy_(0, f, labels.index_select(0, f).flip({2}));
        }
      }
      const torch::Tensor loss = torch::nn::functional::cross_entropy(
          net->forward(image), labels,
          torch::nn::functional::CrossEntropyFuncOptions().weight(weight));
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
      ++batches;
      if (hooks.progress)
        hooks.progress(static_cast<size_t>(std::min(n, i + s.batch)), static_cast<size_t>(n));
    }
    EpochReport report;
    report.epoch = epoch;
    report.epochs = s.epochs;
    report.train_loss = loss_sum / static_cast<double>(batches);
    report.samples_per_second = static_cast<double>(n) / seconds_since(start);
    {
      torch::NoGradGuard no_grad;
      net->eval();
      torch::Tensor confusion = torch::zeros({kEvidenceClasses, kEvidenceClasses}, torch::kLong);
      double val_loss = 0;
      const int64_t m = val.image.size(0);
      for (int64_t i = 0; i < m; i += 64) {
        const torch::Tensor truth = val.labels.slice(0, i, std::min(m, i + 64));
        const torch::Tensor logits =
            net->forward(segmenter_input(val.image.slice(0, i, std::min(m, i + 64))));
        val_loss += torch::nn::functional::cross_entropy(
                        logits, truth,
                        torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kSum))
                        .item<double>();
        confusion += seg_confusion(logits.argmax(1), truth);
      }
      report.val_loss = val_loss / static_cast<double>(val.labels.numel());
      metrics = seg_metrics(confusion);
      report.map.miou = metrics.mean_iou;
      report.map.mean_accuracy = metrics.pixel_accuracy;
    }
    report.seconds = seconds_since(start);
    save_segmenter(net, metrics, s.out);
    model_file::save_checkpoint(*net, optimizer, epoch, checkpoint);
    if (hooks.epoch_done) hooks.epoch_done(report);
  }
  if (done >= s.epochs) {
    // Nothing left to train: score the finished model.
    SegNet finished = load_segmenter(s.out);
    torch::NoGradGuard no_grad;
    metrics = seg_metrics(
        seg_confusion(finished->forward(segmenter_input(val.image)).argmax(1), val.labels));
    save_segmenter(finished, metrics, s.out);
  }
  return metrics;
}

// --- Completion -----------------------------------------------------------------------

EpochReport train_completion(const std::vector<CompletionSample>& train_samples,
                             const std::vector<CompletionSample>& val_samples,
                             const CompletionTrainSettings& s, const TrainHooks& hooks) {
  check_common(s, train_samples.size(), val_samples.size());
  require(s.width >= 4 && s.width <= 128, "--width must be in [4, 128]");
  require(s.room_weight > 0 && s.room_weight <= 100, "--room-weight must be in (0, 100]");
  require(!s.segmenter.empty() || !s.init.empty(),
          "--segmenter is required: the perception net bundled with the completion net");
  torch::set_num_threads(s.threads);
  // Loading builds (randomly initialised) nets before their weights are read: load first,
  // so that the seed alone decides the new net's weights.
  AnticipationModel start;
  if (!s.init.empty()) start = load_anticipation(s.init);
  SegNet segmenter = s.segmenter.empty() ? start.segmenter : load_segmenter(s.segmenter);
  torch::manual_seed(s.seed);
  CompletionNet net = s.init.empty() ? CompletionNet(s.width) : start.completion;
  const CompletionTensors train = completion_tensors(train_samples),
                          val = completion_tensors(val_samples);
  if (s.init.empty()) {
    // Start at the log class frequencies, so the first updates refine a prior rather than
    // learn it.
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> per_class;  // class by class, as frequency_prior
    for (int k = 0; k < 3; ++k) per_class.push_back(train.crops.eq(k).sum({0, 2, 3}));
    const torch::Tensor counts = torch::stack(per_class, 1).to(torch::kFloat) + 1;  // [5, 3]
    net->head->bias.copy_((counts / counts.sum(1, true)).log().flatten());
  }
  const torch::Tensor class_weight = torch::tensor({1.0f, 1.0f, static_cast<float>(s.room_weight)});
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(s.learning_rate));
  const std::string checkpoint = s.out + ".ckpt";
  int done = 0;
  if (s.resume && std::filesystem::exists(checkpoint))
    done = model_file::load_checkpoint(*net, optimizer, checkpoint);
  auto loss_of = [&](const torch::Tensor& logits, const torch::Tensor& crops, bool sum) {
    // [B, 5, 3, H, W] -> [B * 5, 3, H, W] against [B * 5, H, W].
    auto options = torch::nn::functional::CrossEntropyFuncOptions().weight(class_weight);
    if (sum) options = options.reduction(torch::kSum);
    return torch::nn::functional::cross_entropy(
        logits.reshape({-1, 3, kCells, kCells}),
        crops.reshape({-1, kCells, kCells}).to(torch::kLong), options);
  };
  EpochReport report;
  const int64_t n = train.input.size(0);
  for (int epoch = done + 1; epoch <= s.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    Rng rng(mix64(s.seed * 1000003 + static_cast<uint64_t>(epoch)));
    const std::vector<int64_t> order = shuffled(n, rng);
    net->train();
    double loss_sum = 0;
    int64_t batches = 0;
    for (int64_t i = 0; i < n; i += s.batch) {
      const torch::Tensor index = torch::tensor(
          std::vector<int64_t>(order.begin() + i, order.begin() + std::min(n, i + s.batch)));
      const torch::Tensor loss =
          loss_of(net->forward(as_evidence(train.input.index_select(0, index))),
                  train.crops.index_select(0, index), false);
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
      ++batches;
      if (hooks.progress)
        hooks.progress(static_cast<size_t>(std::min(n, i + s.batch)), static_cast<size_t>(n));
    }
    report = {};
    report.epoch = epoch;
    report.epochs = s.epochs;
    report.train_loss = loss_sum / static_cast<double>(batches);
    report.samples_per_second = static_cast<double>(n) / seconds_since(start);
    {
      torch::NoGradGuard no_grad;
      net->eval();
      MapConfusion confusion{};
      RoomHereCounts here;
      double val_loss = 0;
      const int64_t m = val.input.size(0);
      for (int64_t i = 0; i < m; i += 64) {
        const torch::Tensor crops = val.crops.slice(0, i, std::min(m, i + 64));
        const torch::Tensor logits =
            net->forward(as_evidence(val.input.slice(0, i, std::min(m, i + 64))));
        val_loss += loss_of(logits, crops, true).item<double>();
        add_confusion(confusion, logits.argmax(2), crops);
        add_room_here(here, room_belief(logits), crops);
      }
      report.val_loss = val_loss / static_cast<double>(val.crops.numel());
      report.map = map_metrics(confusion);
      here.into(report.map);
    }
    report.seconds = seconds_since(start);
    save_anticipation(segmenter, net, s.out);
    model_file::save_checkpoint(*net, optimizer, epoch, checkpoint);
    if (hooks.epoch_done) hooks.epoch_done(report);
  }
  if (done >= s.epochs) {
    report.epoch = done;
    report.epochs = s.epochs;
    report.map = evaluate_completion(s.out, val_samples);
  }
  return report;
}

void replace_segmenter(const std::string& model, const std::string& segmenter,
                       const std::string& out) {
  save_anticipation(load_segmenter(segmenter), load_anticipation(model).completion, out);
}

MapMetrics evaluate_completion(const std::string& model,
                               const std::vector<CompletionSample>& samples) {
  AnticipationModel m = load_anticipation(model);
  const CompletionTensors val = completion_tensors(samples);
  torch::NoGradGuard no_grad;
  MapConfusion confusion{};
  RoomHereCounts here;
  const int64_t n = val.input.size(0);
  for (int64_t i = 0; i < n; i += 64) {
    const torch::Tensor logits =
        m.completion->forward(as_evidence(val.input.slice(0, i, std::min(n, i + 64))));
    const torch::Tensor crops = val.crops.slice(0, i, std::min(n, i + 64));
    add_confusion(confusion, logits.argmax(2), crops);
    add_room_here(here, room_belief(logits), crops);
  }
  MapMetrics metrics = map_metrics(confusion);
  here.into(metrics);
  return metrics;
}

MapMetrics evaluate_completion_prior(const std::vector<CompletionSample>& train,
                                     const std::vector<CompletionSample>& val_samples) {
  const torch::Tensor prior = frequency_prior(completion_tensors(train));
  const CompletionTensors val = completion_tensors(val_samples);
  return class_map_metrics(prior.unsqueeze(0).expand(val.crops.sizes()), val.crops);
}

MapMetrics evaluate_observed_ceiling(const std::vector<CompletionSample>& train,
                                     const std::vector<CompletionSample>& val_samples) {
  const torch::Tensor prior = frequency_prior(completion_tensors(train));
  const CompletionTensors val = completion_tensors(val_samples);
  // Channel 0 of the evidence is "explored".
  const torch::Tensor seen = (val.input.select(1, 0) > 0).unsqueeze(1).expand(val.crops.sizes());
  const torch::Tensor predicted =
      torch::where(seen, val.crops, prior.unsqueeze(0).expand(val.crops.sizes()).to(torch::kUInt8));
  return class_map_metrics(predicted, val.crops);
}

}  // namespace unscene
