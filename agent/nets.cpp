#include "agent/nets.h"

#include "agent/model_file.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "agent/evidence_map.h"
#include "sim/error.h"

namespace unscene::nets {
namespace {

namespace nn = torch::nn;

constexpr int kClasses = 3;
constexpr int kMapChannels = kNumTargetTypes * kClasses;

FastConv2d down(int in, int out) {
  return FastConv2d(nn::Conv2dOptions(in, out, 4).stride(2).padding(1));
}
// A stride-2 transposed convolution, computed as a sub-pixel convolution: a 3 x 3
// convolution to 4 x `out` channels, then a pixel shuffle to twice the resolution. It can
// express any 4 x 4, stride-2 transposed convolution (each output phase sees a 2 x 2
// neighbourhood of the input) and runs about ten times faster than ConvTranspose2d on
// Debian's CPU LibTorch (docs/paper.md).
void push_up(nn::Sequential& layers, int in, int out) {
  layers->push_back(FastConv2d(nn::Conv2dOptions(in, 4 * out, 3).padding(1)));
  layers->push_back(nn::PixelShuffle(2));
}

}  // namespace

torch::Tensor FastConv2dImpl::forward(const torch::Tensor& input) {
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&options.padding());
  if (!torch::hasMKLDNN() || !input.device().is_cpu() || input.scalar_type() != torch::kFloat ||
      !padding || !c10::holds_alternative<torch::enumtype::kZeros>(options.padding_mode()))
    return Conv2dImpl::forward(input);
  return at::mkldnn_convolution(input, weight, bias, **padding, *options.stride(),
                                *options.dilation(), options.groups());
}

EncoderImpl::EncoderImpl(int in_channels, int width, int features) {
  convs = register_module("convs", nn::Sequential());
  int channels = in_channels;
  for (int i = 0; i < 5; ++i) {  // 64 -> 32 -> 16 -> 8 -> 4 -> 2, width x 1, 2, 4, 4, 4
    const int out = width << std::min(i, 2);
    convs->push_back(down(channels, out));
    convs->push_back(nn::ReLU());
    channels = out;
  }
  linear = register_module("linear", nn::Linear(channels * 2 * 2, features));
}

torch::Tensor EncoderImpl::forward(torch::Tensor x) {
  return torch::relu(linear->forward(convs->forward(x).flatten(1)));
}

DecoderImpl::DecoderImpl(int in_features, int out_channels) {
  const int channels[] = {128, 64, 64, 32, 16};
  linear = register_module("linear", nn::Linear(in_features, channels[0] * 2 * 2));
  deconvs = register_module("deconvs", nn::Sequential());
  for (int i = 0; i < 5; ++i) {  // 2 -> 4 -> 8 -> 16 -> 32 -> 64
    const bool last = i == 4;
    push_up(deconvs, channels[i], last ? out_channels : channels[i + 1]);
    if (!last) {
      deconvs->push_back(nn::BatchNorm2d(channels[i + 1]));
      deconvs->push_back(nn::ReLU());
    }
  }
}

torch::Tensor DecoderImpl::forward(torch::Tensor x) {
  return deconvs->forward(torch::relu(linear->forward(x)).view({x.size(0), 128, 2, 2}));
}

MapperNetImpl::MapperNetImpl(const MapperConfig& c) : config(c) {
  require(c.variant == "lstm" || c.variant == "lstm-nomaps" || c.variant == "cnn",
          "mapper variant must be lstm, lstm-nomaps or cnn, not '" + c.variant + "'");
  image_encoder = register_module("image_encoder", Encoder(3, c.width, c.feature));
  int fused = c.feature;
  if (c.recurrent()) fused += kActionOneHot;
  if (c.uses_maps()) {
    map_encoder = register_module("map_encoder", Encoder(kMapChannels, c.width, c.feature));
    fused += c.feature;
  }
  fuse = register_module("fuse", nn::Linear(fused, c.recurrent() ? c.fuse : c.hidden));
  if (c.recurrent())
    lstm = register_module("lstm", nn::LSTM(nn::LSTMOptions(c.fuse, c.hidden).num_layers(2)));
  decoder = register_module("decoder", Decoder(c.hidden, kMapChannels));
  if (c.aligned) {
    // Dilations 1, 2, 4, 8: a 31-cell (12.6 m) receptive field, enough to carry a room's
    // floor seen in depth to its walls, at full resolution.
    aligned_head = register_module("aligned_head", nn::Sequential());
    int channels = kViewChannels + (c.uses_maps() ? kMapChannels : 0);
    for (int dilation : {1, 2, 4, 8}) {
      aligned_head->push_back(
          FastConv2d(nn::Conv2dOptions(channels, 32, 3).padding(dilation).dilation(dilation)));
      aligned_head->push_back(nn::ReLU());
      channels = 32;
    }
    aligned_head->push_back(FastConv2d(nn::Conv2dOptions(channels, kMapChannels, 1)));
  }
  // He initialisation: with LibTorch's default the map encoder's gradient was 1e-5 against
  // the decoder's 4e-3 at the start (docs/results.md).
  for (auto& module : modules(/*include_self=*/false)) {
    if (auto* conv = module->as<nn::Conv2d>())
      nn::init::kaiming_normal_(conv->weight, 0, torch::kFanIn, torch::kReLU);
    else if (auto* linear = module->as<nn::Linear>())
      nn::init::kaiming_normal_(linear->weight, 0, torch::kFanIn, torch::kReLU);
  }
  // The layers that make logits start at zero, so that a new mapper starts at its cell
  // prior (He-scaled noise on top of it would first have to be unlearnt).
  const auto zero_last_convolution = [](nn::Sequential& layers) {
    torch::NoGradGuard no_grad;
    for (auto it = layers->children().rbegin(); it != layers->children().rend(); ++it)
      if (auto* conv = (*it)->as<nn::Conv2d>()) {
        conv->weight.zero_();
        conv->bias.zero_();
        return;
      }
  };
  zero_last_convolution(decoder->deconvs);
  if (c.aligned) zero_last_convolution(aligned_head);
  cell_prior = register_parameter("cell_prior", torch::zeros({kMapChannels, 64, 64}));
  use_channels_last(*this);
}

torch::Tensor MapperNetImpl::encode_images(torch::Tensor rgb) {
  return image_encoder->forward(channels_last(rgb));
}

torch::Tensor MapperNetImpl::step(torch::Tensor image_features, torch::Tensor previous_actions,
                                  torch::Tensor input_maps, torch::Tensor view, LstmState& state) {
  std::vector<torch::Tensor> parts{image_features};
  if (config.recurrent()) parts.push_back(action_one_hot(previous_actions));
  if (config.uses_maps()) parts.push_back(map_encoder->forward(channels_last(input_maps)));
  torch::Tensor x = torch::relu(fuse->forward(torch::cat(parts, 1)));
  if (config.recurrent()) {
    const int64_t batch = x.size(0);
    if (!state.h.defined()) {
      state.h = torch::zeros({2, batch, config.hidden});
      state.c = torch::zeros({2, batch, config.hidden});
    }
    auto [out, hc] = lstm->forward(x.unsqueeze(0), std::make_tuple(state.h, state.c));
    state.h = std::get<0>(hc);
    state.c = std::get<1>(hc);
    x = out.squeeze(0);
  }
  torch::Tensor logits = decoder->forward(x) + cell_prior;
  if (config.aligned) {
    std::vector<torch::Tensor> grid{view};
    if (config.uses_maps()) grid.push_back(input_maps);
    logits = logits + aligned_head->forward(channels_last(torch::cat(grid, 1)));
  }
  return logits.reshape({x.size(0), kNumTargetTypes, kClasses, 64, 64});
}

PointNetImpl::PointNetImpl(const PointConfig& c) : config(c) {
  require(c.variant == "maps" || c.variant == "nomaps",
          "point predictor variant must be maps or nomaps, not '" + c.variant + "'");
  require(is_point_decoding(c.decode),
          "point predictor decoding must be argmax, mean or median, not '" + c.decode + "'");
  require(c.width >= 1 && c.image_features >= 0, "point predictor sizes must be positive");
  if (c.image_features > 0)
    image_encoder = register_module("image_encoder", Encoder(3, 8, c.image_features));
  const int inputs = (c.uses_maps() ? kClasses : 0) + 3 + kNumTargetTypes + c.image_features;
  // The convolutions run at 32 x 32 (0.81 m cells), a quarter of the cost at 64 x 64, which
  // on two cores was 10-20 minutes an epoch. Dilations 1, 2, 4, 8, 1 give a 33-cell
  // receptive field there: every cell sees the whole crop. A 1 x 1 convolution to 4
  // logits per coarse cell and a pixel shuffle return to 64 x 64, and a 1 x 1 convolution
  // of the full-resolution input adds the room's boundary at its own resolution.
  convs = register_module("convs", nn::Sequential());
  int channels = inputs;
  for (int dilation : {1, 2, 4, 8, 1}) {
    convs->push_back(
        FastConv2d(nn::Conv2dOptions(channels, c.width, 3).padding(dilation).dilation(dilation)));
    convs->push_back(nn::ReLU());
    channels = c.width;
  }
  convs->push_back(FastConv2d(nn::Conv2dOptions(channels, 4, 1)));
  convs->push_back(nn::PixelShuffle(2));
  skip = register_module("skip", FastConv2d(nn::Conv2dOptions(inputs - c.image_features, 1, 1)));
  // (ahead, right) and the distance from the agent: with the last, a 1 x 1 convolution
  // alone can prefer the nearest cell of the target type, the no-learning rule.
  const torch::Tensor points = crop_cell_points().div(kPointScale);
  coordinates = torch::cat({points, points.norm(2, 1, true)}, 1).t().reshape({1, 3, 64, 64});
  use_channels_last(*this);
}

torch::Tensor PointNetImpl::forward(torch::Tensor rgb, torch::Tensor maps, torch::Tensor targets) {
  const int64_t batch = rgb.size(0);
  std::vector<torch::Tensor> parts;
  if (config.uses_maps()) parts.push_back(maps);
  parts.push_back(coordinates.expand({batch, 3, 64, 64}));
  const torch::Tensor target = torch::one_hot(targets, kNumTargetTypes).to(torch::kFloat);
  parts.push_back(
      target.view({batch, kNumTargetTypes, 1, 1}).expand({batch, kNumTargetTypes, 64, 64}));
  const torch::Tensor fine = channels_last(torch::cat(parts, 1));
  torch::Tensor coarse = torch::avg_pool2d(fine, 2);
  if (config.image_features > 0) {
    const torch::Tensor image = image_encoder->forward(channels_last(rgb));
    coarse = torch::cat({coarse, image.view({batch, config.image_features, 1, 1})
                                     .expand({batch, config.image_features, 32, 32})},
                        1);
  }
  return (convs->forward(channels_last(coarse)) + skip->forward(fine)).reshape({batch, 64 * 64});
}

torch::Tensor PointNetImpl::point(torch::Tensor logits) const {
  return decode_points(logits, config.decode);
}

void use_channels_last(torch::nn::Module& net) {
  torch::NoGradGuard no_grad;
  for (auto& p : net.parameters())
    if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
}

torch::Tensor channels_last(const torch::Tensor& x) {
  return x.contiguous(at::MemoryFormat::ChannelsLast);
}

torch::Tensor crop_cell_points() {
  // As ego_crop_point: row 0 farthest ahead, column 0 farthest left, cell centres.
  const double cell = 2 * kPointScale / 64;
  const torch::Tensor index = torch::arange(64, torch::kFloat);
  const torch::Tensor ahead = (31.5 - index).mul(cell).view({64, 1}).expand({64, 64});
  const torch::Tensor right = (index - 31.5).mul(cell).view({1, 64}).expand({64, 64});
  return torch::stack({ahead.reshape({-1}), right.reshape({-1})}, 1);
}

torch::Tensor argmax_points(torch::Tensor logits) {
  return crop_cell_points().index_select(0, logits.argmax(1));
}

torch::Tensor mean_points(torch::Tensor logits) {
  return torch::softmax(logits, 1).matmul(crop_cell_points());
}

torch::Tensor median_points(torch::Tensor logits) {
  const int64_t batch = logits.size(0);
  const auto [weights, cells] = torch::softmax(logits, 1).topk(kMedianCandidates, 1);
  const torch::Tensor points =
      crop_cell_points().index_select(0, cells.reshape({-1})).view({batch, kMedianCandidates, 2});
  // cost[b][i] = sum_j weights[b][j] * |points[b][i] - points[b][j]|
  const torch::Tensor cost = torch::cdist(points, points).mul(weights.unsqueeze(1)).sum(2);
  return points.index({torch::arange(batch), cost.argmin(1)});
}

bool is_point_decoding(const std::string& decode) {
  return std::find(kPointDecodings.begin(), kPointDecodings.end(), decode) != kPointDecodings.end();
}

torch::Tensor decode_points(torch::Tensor logits, const std::string& decode) {
  if (decode == "mean") return mean_points(logits);
  if (decode == "median") return median_points(logits);
  return argmax_points(logits);
}

torch::Tensor target_maps(torch::Tensor maps, torch::Tensor targets) {
  const int64_t batch = maps.size(0);
  const torch::Tensor per_type = maps.view({batch, kNumTargetTypes, kClasses, 64, 64});
  return per_type.index({torch::arange(batch), targets});
}

torch::Tensor view_input(torch::Tensor geometry, torch::Tensor colour) {
  static_assert(kViewChannels == kGeometryClasses + kViewColourChannels);
  return torch::cat({torch::one_hot(geometry.to(torch::kLong), kGeometryClasses)
                         .permute({0, 3, 1, 2})
                         .to(torch::kFloat),
                     colour.to(torch::kFloat).div(255)},
                    1);
}

torch::Tensor warp_maps(torch::Tensor maps, torch::Tensor from, torch::Tensor to) {
  // A cell's point q in `to`'s frame (ahead, right) is R(c_to)^T q + g_to in the episode
  // frame and q' = R(c_from) (R(c_to)^T q + g_to - g_from) in `from`'s, with R(c) =
  // [[cos c, -sin c], [sin c, cos c]] (sim/episode_frame.h): q' = R(c_from - c_to) q + t.
  const torch::Tensor delta = from.select(1, 2) - to.select(1, 2);  // [B]
  const torch::Tensor cd = delta.cos(), sd = delta.sin();
  const torch::Tensor rotation =
      torch::stack({torch::stack({cd, -sd}, 1), torch::stack({sd, cd}, 1)}, 1);  // [B, 2, 2]
  const torch::Tensor cf = from.select(1, 2).cos(), sf = from.select(1, 2).sin();
  const torch::Tensor move = to.slice(1, 0, 2) - from.slice(1, 0, 2);  // [B, 2]
  const torch::Tensor shift = torch::stack({cf * move.select(1, 0) - sf * move.select(1, 1),
                                            sf * move.select(1, 0) + cf * move.select(1, 1)},
                                           1);  // [B, 2]
  const torch::Tensor q = crop_cell_points();   // [4096, 2]
  const torch::Tensor moved =
      torch::matmul(q.unsqueeze(0), rotation.transpose(1, 2)) + shift.unsqueeze(1);  // [B, 4096, 2]
  // grid_sample's normalised coordinates (align_corners false): x = right / 13 m, y =
  // -ahead / 13 m (row 0 ahead).
  const torch::Tensor grid = torch::stack({moved.select(2, 1), -moved.select(2, 0)}, 2)
                                 .div(kPointScale)
                                 .view({-1, 64, 64, 2});
  return torch::nn::functional::grid_sample(maps.contiguous(), grid.to(maps.dtype()),
                                            torch::nn::functional::GridSampleFuncOptions()
                                                .mode(torch::kBilinear)
                                                .padding_mode(torch::kZeros)
                                                .align_corners(false));
}

torch::Tensor action_one_hot(torch::Tensor previous_actions) {
  const torch::Tensor valid = previous_actions.ge(0);
  const torch::Tensor hot =
      torch::one_hot(previous_actions.clamp_min(0), kActionOneHot).to(torch::kFloat);
  return hot * valid.unsqueeze(1).to(torch::kFloat);
}

torch::Tensor one_hot_maps(torch::Tensor classes) {
  const int64_t batch = classes.size(0);
  // [B, 5, 64, 64] -> [B, 5, 64, 64, 3] -> [B, 5, 3, 64, 64]
  return torch::one_hot(classes, kClasses)
      .permute({0, 1, 4, 2, 3})
      .reshape({batch, kMapChannels, 64, 64})
      .to(torch::kFloat);
}

torch::Tensor random_maps(int batch, torch::Generator& generator) {
  torch::Tensor r = torch::rand({batch, kNumTargetTypes, kClasses, 64, 64}, generator);
  r = r / r.sum(2, true);
  return r.view({batch, kMapChannels, 64, 64});
}

torch::Tensor first_maps(const MapperConfig& config, int batch, torch::Generator& generator) {
  if (config.aligned) return torch::zeros({batch, kMapChannels, 64, 64});
  return random_maps(batch, generator);
}

int64_t parameter_count(torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

namespace {

using model_file::field;
using model_file::load_into;
using model_file::open;
using model_file::save;

// The network of `config` with the archive's weights, in eval mode; a config the network
// refuses is an error naming the file.
template <typename Net, typename Config>
Net built_and_loaded(const Config& config, torch::serialize::InputArchive& archive,
                     const std::string& path) {
  Net net = [&] {
    try {
      return Net(config);
    } catch (const Error& e) {
      throw Error(path + ": " + e.what());
    }
  }();
  load_into(*net, archive, path);
  net->eval();
  return net;
}

}  // namespace

void save_mapper(MapperNet& net, const std::string& path) {
  const MapperConfig& c = net->config;
  save(*net, "mapper",
       {{"variant", c.variant},
        {"width", c.width},
        {"feature", c.feature},
        {"fuse", c.fuse},
        {"hidden", c.hidden},
        {"aligned", c.aligned}},
       path);
}

void save_point(PointNet& net, const std::string& path) {
  const PointConfig& c = net->config;
  save(*net, "point",
       {{"architecture", kPointArchitecture},
        {"variant", c.variant},
        {"width", c.width},
        {"image_features", c.image_features},
        {"decode", c.decode}},
       path);
}

MapperNet load_mapper(const std::string& path) {
  torch::serialize::InputArchive archive;
  const nlohmann::json j = open(path, "mapper", archive);
  MapperConfig c;
  c.variant = field(j, "variant", c.variant, path);
  c.width = field(j, "width", c.width, path);
  c.feature = field(j, "feature", c.feature, path);
  c.fuse = field(j, "fuse", c.fuse, path);
  c.hidden = field(j, "hidden", c.hidden, path);
  c.aligned = field(j, "aligned", c.aligned, path);
  return built_and_loaded<MapperNet>(c, archive, path);
}

PointNet load_point(const std::string& path) {
  torch::serialize::InputArchive archive;
  const nlohmann::json j = open(path, "point", archive);
  // Version 1 files (the MLP) record no architecture.
  const int architecture = field(j, "architecture", 1, path);
  if (architecture < kPointArchitecture)
    throw Error(path +
                ": was written by an older point predictor; retrain with unscene train point");
  if (architecture > kPointArchitecture)
    throw Error(path + ": was written by a newer point predictor than this unscene reads");
  PointConfig c;
  c.variant = field(j, "variant", c.variant, path);
  c.width = field(j, "width", c.width, path);
  c.image_features = field(j, "image_features", c.image_features, path);
  c.decode = field(j, "decode", c.decode, path);
  return built_and_loaded<PointNet>(c, archive, path);
}

std::string model_kind(const std::string& path) {
  torch::serialize::InputArchive archive;
  return open(path, "", archive).at("kind").get<std::string>();
}

}  // namespace unscene::nets
