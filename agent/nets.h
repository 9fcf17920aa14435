// The paper's networks in LibTorch (section 4 of the paper; docs/paper.md lists where and
// why they differ). Internal to agent/: nothing outside it includes LibTorch.
//  - MapperNet, f_map: an image encoder f_i, a map encoder f_m over the previous maps, a
//    32-way one-hot of the previous action, concatenated and reduced to `fuse` features,
//    a 2-layer LSTM f_seq and a decoder f_dec of 5 transposed convolutions (BatchNorm and
//    ReLU between them) to 5 types x 3 classes x 64 x 64 logits. Variants (Table 2):
//    "lstm" (the paper's), "lstm-nomaps" (no map input), "cnn" (no memory: f_i only).
//  - PointNet, f_point: per type f_m(M_r) (32 features) times a learned 32-d target
//    embedding, the image features and the target one-hot, through an MLP to the point in
//    the agent's frame, divided by kPointScale. Variant "nomaps" drops the maps.
#pragma once

#include <torch/torch.h>

#include <string>

#include "sim/room_types.h"

namespace unscene::nets {

constexpr int kActionOneHot = 32;
constexpr double kPointScale = 13;  // metres: half a crop's side

struct MapperConfig {
  std::string variant = "lstm";
  int width = 16;     // channels of the encoders' first convolution; doubled per layer
  int feature = 256;  // f_i and f_m output (the paper's 256)
  int fuse = 512;     // the LSTM input (the paper's 512)
  int hidden = 256;   // the LSTM's hidden units (the paper's 512)
  bool uses_maps() const { return variant == "lstm"; }
  bool recurrent() const { return variant != "cnn"; }
};

struct PointConfig {
  std::string variant = "maps";  // or "nomaps"
  int width = 16;
  int feature = 256;    // image features
  int map_feature = 32; // per type (the paper's 32)
  int hidden = 256;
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
  // the input maps [B, 15, 64, 64] (probabilities; ignored by variants without maps).
  // Returns logits [B, 5, 3, 64, 64].
  torch::Tensor step(torch::Tensor image_features, torch::Tensor previous_actions,
                     torch::Tensor input_maps, LstmState& state);

  MapperConfig config;
  Encoder image_encoder{nullptr}, map_encoder{nullptr};
  torch::nn::Linear fuse{nullptr};
  torch::nn::LSTM lstm{nullptr};
  Decoder decoder{nullptr};
  // A learned logit per type, class and cell added to the decoder's output, initialised
  // to the log class frequencies of the training crops: the spatial prior, which Adam's
  // bounded steps would otherwise take thousands of updates to learn (docs/paper.md).
  torch::Tensor cell_prior;
};
TORCH_MODULE(MapperNet);

struct PointNetImpl : torch::nn::Module {
  explicit PointNetImpl(const PointConfig& config);
  // RGB [B, 3, 64, 64], maps [B, 15, 64, 64] (undefined for "nomaps"), targets [B] -> [B, 2]
  // (ahead, right) / kPointScale.
  torch::Tensor forward(torch::Tensor rgb, torch::Tensor maps, torch::Tensor targets);

  PointConfig config;
  Encoder image_encoder{nullptr}, map_encoder{nullptr};
  torch::nn::Embedding target_embedding{nullptr};
  torch::nn::Sequential mlp{nullptr};
};
TORCH_MODULE(PointNet);

// The 32-way one-hot of previous actions [B] (-1 gives zeros).
torch::Tensor action_one_hot(torch::Tensor previous_actions);
// Class maps [B, 5, 64, 64] (long) -> one-hot probabilities [B, 15, 64, 64].
torch::Tensor one_hot_maps(torch::Tensor classes);
// A random input map for t = 0, as at inference in the paper: per cell, random class
// probabilities. [B, 15, 64, 64].
torch::Tensor random_maps(int batch, torch::Generator& generator);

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
