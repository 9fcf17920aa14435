// The paper's networks in LibTorch (section 4 of the paper; docs/paper.md lists where and
// why they differ). Internal to agent/: nothing outside it includes LibTorch.
//  - MapperNet, f_map: an image encoder f_i, a map encoder f_m over the previous maps, a
//    32-way one-hot of the previous action, concatenated and reduced to `fuse` features,
//    a 2-layer LSTM f_seq and a decoder f_dec of 5 transposed convolutions (BatchNorm and
//    ReLU between them) to 5 types x 3 classes x 64 x 64 logits. Variants (Table 2):
//    "lstm" (the paper's), "lstm-nomaps" (no map input), "cnn" (no memory: f_i only).
//    `aligned` (docs/paper.md, deviation 13) adds a path that stays on the output grid: a
//    small dilated conv head over the view projected with its depth into the crop (floor
//    and obstacles, and their colours) and, for
//    "lstm", its previous maps warped by the GPS+compass change, whose logits are added to
//    the decoder's. The global path through the 256-wide bottleneck alone stays at the
//    prior on this machine's budget.
//  - PointNet, f_point: a spatial heatmap over the 64 x 64 cells of the agent's 26 m
//    egocentric crop (not the paper's MLP; docs/paper.md says why). Its input per cell is
//    the target type's 3 belief-map classes, the cell's position (ahead, right and distance
//    from the agent), the target type one-hot and, optionally, a few image features
//    broadcast to every cell. Dilated 3 x 3 convolutions at half resolution and a sub-pixel
//    step make one logit per cell; the softmax over the cells is a distribution, and its
//    argmax cell or its mean the point in the agent's frame. Variant "nomaps" (the paper's
//    no-map baseline) has no map channels: it learns a per-type spatial prior.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "sim/room_types.h"

namespace unscene::nets {

// A Conv2d (same options, same parameter names, so model files are unchanged) that calls
// oneDNN directly on the CPU. LibTorch's dispatcher sends small inputs (batch 1, a 16 x 16
// map with 64 channels) to its reference implementation, 20-40x slower than oneDNN on the
// same layer: the U-Net's two innermost levels took 16 of its 17 ms a step that way
// (docs/performance.md). Elsewhere (no oneDNN, another device) it is a plain Conv2d.
class FastConv2dImpl : public torch::nn::Conv2dImpl {
 public:
  using Conv2dImpl::Conv2dImpl;
  torch::Tensor forward(const torch::Tensor& input);
};
TORCH_MODULE(FastConv2d);

constexpr int kActionOneHot = 32;
constexpr double kPointScale = 13;  // metres: half a crop's side

struct MapperConfig {
  std::string variant = "lstm";
  int width = 16;     // channels of the encoders' first convolution; doubled per layer
  int feature = 256;  // f_i and f_m output (the paper's 256)
  int fuse = 512;     // the LSTM input (the paper's 512)
  int hidden = 256;   // the LSTM's hidden units (the paper's 512)
  bool aligned = false;
  bool uses_maps() const { return variant == "lstm"; }
  bool recurrent() const { return variant != "cnn"; }
};

// The point model files' architecture version: 1 was the MLP (no version field), 2 the
// heatmap. A file of another version is refused with a message to retrain.
constexpr int kPointArchitecture = 2;

// How a heatmap becomes a point: its most likely cell ("argmax"), the mean of the cells
// under it ("mean"), or its likely cell nearest to the others on average ("median").
inline const std::vector<std::string> kPointDecodings = {"argmax", "mean", "median"};
bool is_point_decoding(const std::string& decode);

struct PointConfig {
  std::string variant = "maps";   // or "nomaps"
  int width = 32;                 // channels of the dilated convolutions
  int image_features = 8;         // image features broadcast to every cell; 0: no image
  std::string decode = "argmax";  // the point of a heatmap: one of kPointDecodings
  bool uses_maps() const { return variant == "maps"; }
};

// Five stride-2 convolutions from 64 x 64 to 2 x 2, then a linear layer and ReLU.
struct EncoderImpl : torch::nn::Module {
  EncoderImpl(int in_channels, int width, int features);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::Sequential convs{nullptr};
  torch::nn::Linear linear{nullptr};
};
TORCH_MODULE(Encoder);

// A feature vector up to 64 x 64 through 5 transposed convolutions.
struct DecoderImpl : torch::nn::Module {
  DecoderImpl(int in_features, int out_channels);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::Linear linear{nullptr};
  torch::nn::Sequential deconvs{nullptr};
};
TORCH_MODULE(Decoder);

struct LstmState {
  torch::Tensor h, c;  // [layers, batch, hidden]; undefined before the first step
};

struct MapperNetImpl : torch::nn::Module {
  explicit MapperNetImpl(const MapperConfig& config);
  // RGB [N, 3, 64, 64] in [0, 1] -> [N, feature].
  torch::Tensor encode_images(torch::Tensor rgb);
  // One step for a batch: image features [B, feature], previous actions [B] (-1 for none),
  // the input maps [B, 15, 64, 64] (probabilities; ignored by variants without maps; for
  // an aligned mapper, warped into this step's crop: warp_maps), the view projected into
  // the crop [B, kViewChannels, 64, 64] (view_input; only read by an aligned mapper).
  // Returns logits [B, 5, 3, 64, 64].
  torch::Tensor step(torch::Tensor image_features, torch::Tensor previous_actions,
                     torch::Tensor input_maps, torch::Tensor view, LstmState& state);

  MapperConfig config;
  Encoder image_encoder{nullptr}, map_encoder{nullptr};
  torch::nn::Linear fuse{nullptr};
  torch::nn::LSTM lstm{nullptr};
  Decoder decoder{nullptr};
  torch::nn::Sequential aligned_head{nullptr};  // only with config.aligned
  // A learned logit per type, class and cell added to the decoder's output, initialised
  // to the log class frequencies of the training crops: the spatial prior, which Adam's
  // bounded steps would otherwise take thousands of updates to learn (docs/paper.md).
  torch::Tensor cell_prior;
};
TORCH_MODULE(MapperNet);

struct PointNetImpl : torch::nn::Module {
  explicit PointNetImpl(const PointConfig& config);
  // RGB [B, 3, 64, 64] in [0, 1], the target type's maps [B, 3, 64, 64] (target_maps();
  // undefined for "nomaps"), targets [B] -> logits [B, 64 * 64] over the crop's cells,
  // row-major (row 0 ahead, column 0 left, as the crops).
  torch::Tensor forward(torch::Tensor rgb, torch::Tensor maps, torch::Tensor targets);
  // Logits [B, 64 * 64] -> the point, (ahead, right) metres, by config.decode.
  torch::Tensor point(torch::Tensor logits) const;

  PointConfig config;
  Encoder image_encoder{nullptr};        // only with image_features > 0
  torch::nn::Sequential convs{nullptr};  // at 32 x 32, then up to 64 x 64
  FastConv2d skip{nullptr};              // at 64 x 64, from the maps and coordinates
  torch::Tensor coordinates;             // [1, 3, 64, 64]: (ahead, right, distance) / kPointScale
};
TORCH_MODULE(PointNet);

// Puts the convolution weights of `net` in channels-last (NHWC) order. With inputs in the
// same order (`channels_last`) LibTorch's CPU convolutions take oneDNN's fast path: about
// 3x faster at batch 1 and 2x in training at this project's widths (docs/performance.md).
// Every net calls it in its constructor; call it again after anything that replaces the
// parameters' storage (loading a checkpoint). Outputs may then be channels-last: reshape
// them, never view.
void use_channels_last(torch::nn::Module& net);
torch::Tensor channels_last(const torch::Tensor& x);

// The crop's cell centres in the agent's frame, (ahead, right) metres: [64 * 64, 2],
// row-major (sim/topdown.h ego_crop_point).
torch::Tensor crop_cell_points();
// The heatmap's decodings, [B, 64 * 64] -> [B, 2] metres: the most likely cell's centre;
// the mean of the cells' centres under the softmax (the point of least expected squared
// distance); among the kMedianCandidates likeliest cells, the one of least expected distance
// to them (a discrete geometric median: least expected error, and a cell the heatmap
// believes in, never the empty middle between two candidate rooms); and by name.
constexpr int kMedianCandidates = 256;
torch::Tensor argmax_points(torch::Tensor logits);
torch::Tensor mean_points(torch::Tensor logits);
torch::Tensor median_points(torch::Tensor logits);
torch::Tensor decode_points(torch::Tensor logits, const std::string& decode);
// The target type's three class channels of belief maps [B, 15, 64, 64] -> [B, 3, 64, 64].
torch::Tensor target_maps(torch::Tensor maps, torch::Tensor targets);

// The aligned mapper's view input: project_view's cell classes [B, 64, 64] (integer) one-hot
// and its colours [B, 6, 64, 64] (uint8) in [0, 1]: [B, kViewChannels, 64, 64] float.
constexpr int kViewChannels = 9;
torch::Tensor view_input(torch::Tensor geometry, torch::Tensor colour);

// Maps [B, C, 64, 64] laid out as the crops of poses `from` [B, 3] (GPS x, y, compass) as
// the crops of poses `to` lay them out: bilinear, zero where `from`'s crop saw nothing.
torch::Tensor warp_maps(torch::Tensor maps, torch::Tensor from, torch::Tensor to);

// The 32-way one-hot of previous actions [B] (-1 gives zeros).
torch::Tensor action_one_hot(torch::Tensor previous_actions);
// Class maps [B, 5, 64, 64] (long) -> one-hot probabilities [B, 15, 64, 64].
torch::Tensor one_hot_maps(torch::Tensor classes);
// A random input map for t = 0, as at inference in the paper: per cell, random class
// probabilities. [B, 15, 64, 64].
torch::Tensor random_maps(int batch, torch::Generator& generator);
// The input map at t = 0 for `config`: random (the paper) or, for an aligned mapper, all
// zeros, which its warped maps read as "nothing known" (random ones would be copied).
torch::Tensor first_maps(const MapperConfig& config, int batch, torch::Generator& generator);

// Model files: a LibTorch archive holding the kind, the config as JSON and the parameters
// and buffers (in half precision, to keep shipped weights small). Writes atomically.
void save_mapper(MapperNet& net, const std::string& path);
void save_point(PointNet& net, const std::string& path);
// Throws Error naming the file: missing, not a model file, another kind of model, or
// parameters whose names or shapes do not match the config it records.
MapperNet load_mapper(const std::string& path);
PointNet load_point(const std::string& path);
// The kind a model file records ("mapper" or "point"); throws Error like the loaders.
std::string model_kind(const std::string& path);

int64_t parameter_count(torch::nn::Module& module);

}  // namespace unscene::nets
