// The policy network behind agent/policy.h and its trainer (agent/ppo.h), internal to
// agent/. Sized for CPU (docs/paper.md): where the paper encodes depth with a ResNeXt of
// half width and GroupNorm into a 512-unit LSTM, this encoder is four strided
// convolutions with GroupNorm, 16 to 64 channels, on a 64 x 64 depth image, into a
// 2-layer LSTM of 256 units. The map encoder (the paper's g_M) is the same at half width
// over the target type's three belief-map classes.
#pragma once

#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <tuple>

#include "agent/belief_maps.h"
#include "sim/observation.h"

namespace unscene::policy {

constexpr int kImage = 64;      // the images' side after block averaging
constexpr int kNumActions = 4;  // STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT
constexpr int kGoalFeatures = 4;
constexpr const char* kModelKind = "policy";

struct Config {
  std::string task = "pointnav";  // "pointnav" or "roomnav"
  bool rgb = false;
  bool maps = false;
  int width = 16;     // the encoder's first-layer channels
  int feature = 256;  // the visual feature
  int hidden = 256;   // LSTM units
  int layers = 2;

  int visual_channels() const { return 1 + (rgb ? 3 : 0); }
  nlohmann::json to_json() const;
  // Throws Error naming `path` for a config out of range.
  static Config from_json(const nlohmann::json& j, const std::string& path);
};

// The inputs of N steps, row by row. Tensors a config does not take stay undefined.
struct Inputs {
  torch::Tensor visual;    // [N, C, 64, 64]: depth (metres / 10), then RGB in [0, 1]
  torch::Tensor maps;      // [N, 3, 64, 64]: the target type's class probabilities
  torch::Tensor goal;      // [N, 4]: distance / 5, cos and sin of the bearing, min(distance, 1)
  torch::Tensor target;    // [N] int64: the target type
  torch::Tensor previous;  // [N] int64: 0 at the first step, else 1 + the previous action

  static Inputs zeros(const Config& config, int64_t rows);
  // Rows `index` of every tensor.
  Inputs select(const torch::Tensor& index) const;
  // Row `row` from one observation. `goal` (episode frame) for point-goal policies, `maps`
  // for those that take maps.
  void fill(int64_t row, const Config& config, const Observation& observation,
            const std::optional<Eigen::Vector2d>& goal, const BeliefMaps* beliefs);
};

using State = std::tuple<torch::Tensor, torch::Tensor>;  // h and c, [layers, B, hidden]

struct Output {
  torch::Tensor logits;  // [T, B, 4]
  torch::Tensor values;  // [T, B]
  State state;           // after the last step
};

class NetImpl : public torch::nn::Module {
 public:
  explicit NetImpl(const Config& config);
  // T steps of B episodes, inputs row t * B + b. masks [T, B]: 0 where an episode begins,
  // whose state is reset to zeros before that step. With `critic_trains_trunk` false the
  // value head reads the LSTM's outputs detached: its loss then trains the head alone.
  Output forward(const Inputs& inputs, int64_t steps, int64_t batch, const torch::Tensor& masks,
                 State state, bool critic_trains_trunk = true);
  State initial_state(int64_t batch) const;
  const Config& config() const { return config_; }

 private:
  Config config_;
  torch::nn::Sequential encoder{nullptr}, map_encoder{nullptr};
  torch::nn::Linear goal_fc{nullptr};
  torch::nn::Embedding previous_embedding{nullptr}, target_embedding{nullptr};
  torch::nn::LSTM lstm{nullptr};
  torch::nn::Linear actor{nullptr}, critic{nullptr};
};
TORCH_MODULE(Net);

// A model file's net (kind "policy"), in evaluation mode; throws Error naming the file.
Net load(const std::string& path);
void save(Net& net, const std::string& path, const nlohmann::json& extra = {});

}  // namespace unscene::policy
