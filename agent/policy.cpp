#include "agent/policy.h"

#include <cmath>
#include <map>

#include "agent/model_file.h"
#include "agent/nets.h"
#include "agent/policy_net.h"
#include "sim/episode_frame.h"
#include "sim/error.h"
#include "sim/random.h"

namespace unscene::policy {
namespace {

using json = nlohmann::json;
namespace nn = torch::nn;

// Strided convolutions with GroupNorm, 64 -> 4 cells a side, then a linear layer.
nn::Sequential make_encoder(int in, int width, int feature) {
  nn::Sequential net;
  const auto block = [&](int from, int to, int kernel) {
    net->push_back(
        nets::FastConv2d(nn::Conv2dOptions(from, to, kernel).stride(2).padding(kernel / 2)));
    net->push_back(nn::GroupNorm(4, to));
    net->push_back(nn::ReLU());
  };
  block(in, width, 5);
  block(width, 2 * width, 3);
  block(2 * width, 2 * width, 3);
  block(2 * width, 4 * width, 3);
  net->push_back(nn::Flatten());
  net->push_back(nn::Linear(4 * width * 4 * 4, feature));
  net->push_back(nn::ReLU());
  return net;
}

constexpr int kMapFeature = 128;
constexpr int kEmbedding = 32;

// The mean of each factor x factor block: images of any multiple of 64 a side become 64.
template <typename T>
void block_mean(const T* image, int width, int height, int channels, float scale, float* out) {
  const int fx = width / kImage, fy = height / kImage;
  const float norm = scale / static_cast<float>(fx * fy);
  for (int c = 0; c < channels; ++c)
    for (int y = 0; y < kImage; ++y)
      for (int x = 0; x < kImage; ++x) {
        float sum = 0;
        for (int dy = 0; dy < fy; ++dy)
          for (int dx = 0; dx < fx; ++dx)
            sum +=
                static_cast<float>(image[((y * fy + dy) * width + (x * fx + dx)) * channels + c]);
        out[(c * kImage + y) * kImage + x] = sum * norm;
      }
}

}  // namespace

json Config::to_json() const {
  return {{"task", task},       {"rgb", rgb},       {"maps", maps},    {"width", width},
          {"feature", feature}, {"hidden", hidden}, {"layers", layers}};
}

Config Config::from_json(const json& j, const std::string& path) {
  using model_file::field;
  Config c;
  c.task = field<std::string>(j, "task", c.task, path);
  c.rgb = field<bool>(j, "rgb", c.rgb, path);
  c.maps = field<bool>(j, "maps", c.maps, path);
  c.width = field<int>(j, "width", c.width, path);
  c.feature = field<int>(j, "feature", c.feature, path);
  c.hidden = field<int>(j, "hidden", c.hidden, path);
  c.layers = field<int>(j, "layers", c.layers, path);
  if (c.task != "pointnav" && c.task != "roomnav")
    throw Error(path + ": policy task must be pointnav or roomnav, not '" + c.task + "'");
  if (c.task == "pointnav" && c.maps) throw Error(path + ": a point-goal policy takes no maps");
  const auto in = [](int v, int lo, int hi) { return v >= lo && v <= hi; };
  if (!in(c.width, 4, 256) || c.width % 4 != 0 || !in(c.feature, 1, 4096) ||
      !in(c.hidden, 1, 4096) || !in(c.layers, 1, 8))
    throw Error(path +
                ": policy config out of range (width a multiple of 4 in [4, 256], "
                "feature and hidden in [1, 4096], layers in [1, 8])");
  return c;
}

Inputs Inputs::zeros(const Config& config, int64_t rows) {
  Inputs in;
  in.visual = torch::zeros({rows, config.visual_channels(), kImage, kImage});
  if (config.maps) in.maps = torch::zeros({rows, 3, kImage, kImage});
  if (config.task == "pointnav")
    in.goal = torch::zeros({rows, kGoalFeatures});
  else
    in.target = torch::zeros({rows}, torch::kInt64);
  in.previous = torch::zeros({rows}, torch::kInt64);
  return in;
}

Inputs Inputs::select(const torch::Tensor& index) const {
  const auto pick = [&](const torch::Tensor& t) {
    return t.defined() ? t.index_select(0, index) : torch::Tensor();
  };
  return {pick(visual), pick(maps), pick(goal), pick(target), pick(previous)};
}

void Inputs::fill(int64_t row, const Config& config, const Observation& o,
                  const std::optional<Eigen::Vector2d>& goal_point, const BeliefMaps* beliefs) {
  if (o.width % kImage != 0 || o.height % kImage != 0 || o.depth.empty())
    throw Error("a policy needs depth images a multiple of " + std::to_string(kImage) +
                " pixels a side, not " + std::to_string(o.width) + " x " +
                std::to_string(o.height));
  float* v = visual[row].data_ptr<float>();
  block_mean(o.depth.data(), o.width, o.height, 1, 1.0f, v);
  if (config.rgb) {
    if (o.rgb.empty()) throw Error("a policy that takes RGB was given no RGB image");
    block_mean(o.rgb.data(), o.width, o.height, 3, 1.0f / 255, v + kImage * kImage);
  }
  if (config.maps) {
    if (!beliefs || beliefs->size != kImage)
      throw Error("a policy that takes maps was given none of 64 x 64 cells");
    const float* source =
        &beliefs->probability[static_cast<size_t>(index_of(o.target)) * 3 * kImage * kImage];
    std::copy(source, source + 3 * kImage * kImage, maps[row].data_ptr<float>());
  }
  if (config.task == "pointnav") {
    if (!goal_point) throw Error("a point-goal policy was given no goal");
    const Eigen::Vector2d g = to_agent_frame(o.gps, o.compass, *goal_point);
    const double distance = g.norm();
    const double bearing = std::atan2(g.y(), g.x());
    float* out = goal[row].data_ptr<float>();
    out[0] = static_cast<float>(distance / 5);
    out[1] = static_cast<float>(std::cos(bearing));
    out[2] = static_cast<float>(std::sin(bearing));
    out[3] = static_cast<float>(std::min(distance, 1.0));
  } else {
    target[row] = index_of(o.target);
  }
  previous[row] = o.previous_action ? 1 + static_cast<int64_t>(*o.previous_action) : 0;
}

NetImpl::NetImpl(const Config& config) : config_(config) {
  encoder = register_module("encoder",
                            make_encoder(config.visual_channels(), config.width, config.feature));
  int lstm_in = config.feature + kEmbedding;
  previous_embedding =
      register_module("previous_embedding", nn::Embedding(kNumActions + 1, kEmbedding));
  if (config.maps) {
    map_encoder = register_module("map_encoder", make_encoder(3, config.width / 2, kMapFeature));
    lstm_in += kMapFeature;
  }
  if (config.task == "pointnav")
    goal_fc = register_module("goal_fc", nn::Linear(kGoalFeatures, kEmbedding));
  else
    target_embedding =
        register_module("target_embedding", nn::Embedding(kNumTargetTypes, kEmbedding));
  lstm_in += kEmbedding;
  lstm = register_module(
      "lstm", nn::LSTM(nn::LSTMOptions(lstm_in, config.hidden).num_layers(config.layers)));
  actor = register_module("actor", nn::Linear(config.hidden, kNumActions));
  critic = register_module("critic", nn::Linear(config.hidden, 1));
  // Near-uniform first actions, as habitat-baselines' categorical head starts.
  torch::NoGradGuard no_grad;
  actor->weight.mul_(0.01);
  actor->bias.zero_();
}

State NetImpl::initial_state(int64_t batch) const {
  return {torch::zeros({config_.layers, batch, config_.hidden}),
          torch::zeros({config_.layers, batch, config_.hidden})};
}

Output NetImpl::forward(const Inputs& in, int64_t steps, int64_t batch, const torch::Tensor& masks,
                        State state, bool critic_trains_trunk) {
  std::vector<torch::Tensor> parts = {encoder->forward(in.visual),
                                      previous_embedding->forward(in.previous)};
  if (config_.maps) parts.push_back(map_encoder->forward(in.maps));
  parts.push_back(config_.task == "pointnav" ? torch::relu(goal_fc->forward(in.goal))
                                             : target_embedding->forward(in.target));
  const torch::Tensor x = torch::cat(parts, 1).view({steps, batch, -1});
  auto [h, c] = state;
  std::vector<torch::Tensor> outputs;
  outputs.reserve(steps);
  for (int64_t t = 0; t < steps; ++t) {
    const torch::Tensor m = masks[t].view({1, batch, 1});
    auto [out, next] = lstm->forward(x[t].unsqueeze(0), State{h * m, c * m});
    h = std::get<0>(next);
    c = std::get<1>(next);
    outputs.push_back(out[0]);
  }
  const torch::Tensor y = torch::stack(outputs);  // [T, B, hidden]
  const torch::Tensor critic_input = critic_trains_trunk ? y : y.detach();
  return {actor->forward(y), critic->forward(critic_input).squeeze(-1), State{h, c}};
}

Net load(const std::string& path) {
  torch::serialize::InputArchive archive;
  const json config = model_file::open(path, kModelKind, archive);
  Net net(Config::from_json(config, path));
  model_file::load_into(*net, archive, path);
  net->to(torch::kFloat);
  net->eval();
  return net;
}

void save(Net& net, const std::string& path, const json& extra) {
  json config = net->config().to_json();
  for (const auto& [key, value] : extra.items()) config[key] = value;
  model_file::save(*net, kModelKind, config, path);
}

}  // namespace unscene::policy

namespace unscene {
namespace {

// One loaded copy of each policy file per thread, shared by the episodes that thread runs.
// One copy shared by every thread made results depend on which thread ran an episode: two
// identical 2-thread evals of the shipped point-goal policy differed in 3 of 16 episodes;
// with a copy per thread they match each other and the 1-thread run.
policy::Net cached_policy(const std::string& path) {
  thread_local std::map<std::string, policy::Net> loaded;
  auto it = loaded.find(path);
  if (it == loaded.end()) {
    torch::set_num_threads(1);  // episodes run on the run's threads, each inference on its own
    it = loaded.emplace(path, policy::load(path)).first;
  }
  return it->second;
}

// One step of a recurrent policy: its likeliest action, or one drawn from its distribution.
struct Stepper {
  Stepper(const std::string& path, const PolicyActing& acting)
      : net(cached_policy(path)), sample(acting.sample), rng(acting.seed) {
    reset();
  }
  void reset() { state = net->initial_state(1); }
  Action step(const Observation& o, const std::optional<Eigen::Vector2d>& goal,
              const BeliefMaps* beliefs) {
    torch::NoGradGuard no_grad;
    policy::Inputs in = policy::Inputs::zeros(net->config(), 1);
    in.fill(0, net->config(), o, goal, beliefs);
    const bool first = !o.previous_action.has_value();
    const policy::Output out =
        net->forward(in, 1, 1, torch::full({1, 1}, first ? 0.0f : 1.0f), state);
    state = out.state;
    const torch::Tensor logits = out.logits.view({-1});
    if (!sample) return static_cast<Action>(logits.argmax().item<int64_t>());
    const torch::Tensor p = torch::softmax(logits, 0);
    double u = rng.uniform();
    for (int a = 0; a < policy::kNumActions - 1; ++a) {
      u -= p[a].item<double>();
      if (u < 0) return static_cast<Action>(a);
    }
    return static_cast<Action>(policy::kNumActions - 1);
  }

  policy::Net net;
  policy::State state;
  bool sample;
  Rng rng;
};

}  // namespace

PolicyInputs check_policy_model(const std::string& path, const std::string& task) {
  const policy::Net net = cached_policy(path);
  const policy::Config& c = net->config();
  if (!task.empty() && c.task != task)
    throw Error(path + ": a " + c.task + " policy, but a " + task + " policy is needed");
  return {c.task, c.rgb, c.maps, c.width, c.feature, c.hidden, c.layers};
}

struct PolicyNavigator::Impl {
  Impl(const std::string& path, const PolicyActing& acting) : stepper(path, acting) {}
  Stepper stepper;
};

PolicyNavigator::PolicyNavigator(const std::string& path, const PolicyActing& acting)
    : impl_(new Impl(path, acting)) {
  check_policy_model(path, "pointnav");
}
PolicyNavigator::~PolicyNavigator() = default;
void PolicyNavigator::reset() { impl_->stepper.reset(); }
Action PolicyNavigator::act(const Observation& o, const Eigen::Vector2d& goal) {
  return impl_->stepper.step(o, goal, nullptr);
}

struct PolicyAgent::Impl {
  Impl(const std::string& path, const PolicyActing& acting, std::unique_ptr<Mapper> m)
      : stepper(path, acting), mapper(std::move(m)) {}
  Stepper stepper;
  std::unique_ptr<Mapper> mapper;
  std::optional<BeliefMaps> beliefs;
};

PolicyAgent::PolicyAgent(const std::string& path, std::unique_ptr<Mapper> mapper,
                         const PolicyActing& acting)
    : impl_(new Impl(path, acting, std::move(mapper))) {
  const PolicyInputs inputs = check_policy_model(path, "roomnav");
  if (inputs.maps && !impl_->mapper)
    throw Error(path + ": a policy that takes maps needs a mapper");
}
PolicyAgent::~PolicyAgent() = default;

void PolicyAgent::reset(const Observation&) {
  impl_->stepper.reset();
  impl_->beliefs.reset();
  if (impl_->mapper) impl_->mapper->reset();
}

Action PolicyAgent::act(const Observation& o) {
  if (impl_->mapper) impl_->beliefs = impl_->mapper->update(o);
  return impl_->stepper.step(o, std::nullopt, impl_->beliefs ? &*impl_->beliefs : nullptr);
}

AgentDebug PolicyAgent::debug() const {
  AgentDebug d;
  d.beliefs = impl_->beliefs;
  return d;
}

}  // namespace unscene
