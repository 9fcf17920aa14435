#include "agent/learned.h"

#include <map>
#include <mutex>

#include "agent/dataset.h"
#include "agent/evidence_map.h"
#include "agent/nets.h"
#include "sim/error.h"

namespace unscene {
namespace {

// One loaded copy of each model file per process.
template <typename Net>
Net cached(const std::string& path, Net (*load)(const std::string&)) {
  static std::mutex mutex;
  static std::map<std::string, Net> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = loaded.find(path);
  if (it == loaded.end()) {
    // Episodes run in parallel on the run's threads; each inference stays on its own.
    torch::set_num_threads(1);
    it = loaded.emplace(path, load(path)).first;
  }
  return it->second;
}

torch::Tensor image_tensor(const Observation& o) {
  std::vector<uint8_t> rgb = model_image(o);
  return torch::from_blob(rgb.data(), {1, kModelImageSize, kModelImageSize, 3}, torch::kUInt8)
      .permute({0, 3, 1, 2})
      .to(torch::kFloat)
      .div(255);
}

torch::Tensor maps_tensor(const BeliefMaps& b) {
  return torch::from_blob(const_cast<float*>(b.probability.data()),
                          {1, kNumTargetTypes * 3, b.size, b.size}, torch::kFloat)
      .clone();
}

}  // namespace

struct LearnedMapper::Impl {
  nets::MapperNet net{nullptr};
  uint64_t seed;
  nets::LstmState state;
  torch::Tensor previous;       // the last prediction's probabilities [1, 15, 64, 64]
  torch::Tensor previous_pose;  // [1, 3]: the GPS and compass it was made at; undefined at first
};

LearnedMapper::LearnedMapper(const std::string& path, uint64_t seed) : impl_(new Impl) {
  impl_->net = cached(path, &nets::load_mapper);
  impl_->seed = seed;
}

LearnedMapper::~LearnedMapper() = default;

void LearnedMapper::reset() {
  impl_->state = {};
  torch::Generator generator = at::detail::createCPUGenerator(impl_->seed);
  impl_->previous = nets::first_maps(impl_->net->config, 1, generator);
  impl_->previous_pose = torch::Tensor();
}

BeliefMaps LearnedMapper::update(const Observation& o) {
  c10::InferenceMode inference;
  Impl& m = *impl_;
  if (!m.previous.defined()) reset();
  const torch::Tensor features = m.net->encode_images(image_tensor(o));
  const torch::Tensor action = torch::full(
      {1}, o.previous_action ? static_cast<int64_t>(*o.previous_action) : -1, torch::kLong);
  torch::Tensor input = m.previous, view;
  if (m.net->config.aligned) {
    const torch::Tensor pose =
        torch::tensor({static_cast<float>(o.gps.x()), static_cast<float>(o.gps.y()),
                       static_cast<float>(o.compass)})
            .view({1, 3});
    if (m.previous_pose.defined()) input = nets::warp_maps(m.previous, m.previous_pose, pose);
    m.previous_pose = pose;
    require(!o.depth.empty(), "the aligned mapper needs a depth view");
    ViewCells cells = project_view(o.rgb, o.depth, o.width, o.height, kCropCells);
    view = nets::view_input(
        torch::from_blob(cells.geometry.data(), {1, kCropCells, kCropCells}, torch::kUInt8),
        torch::from_blob(cells.colour.data(), {1, kViewColourChannels, kCropCells, kCropCells},
                         torch::kUInt8));
  }
  const torch::Tensor logits = m.net->step(features, action, input, view, m.state);
  const torch::Tensor probability = torch::softmax(logits, 2).contiguous();  // [1, 5, 3, 64, 64]
  m.previous = probability.view({1, kNumTargetTypes * 3, kCropCells, kCropCells});
  BeliefMaps maps(kCropCells);
  std::memcpy(maps.probability.data(), probability.data_ptr<float>(),
              maps.probability.size() * sizeof(float));
  return maps;
}

struct LearnedPointPredictor::Impl {
  nets::PointNet net{nullptr};
};

LearnedPointPredictor::LearnedPointPredictor(const std::string& path) : impl_(new Impl) {
  impl_->net = cached(path, &nets::load_point);
}

LearnedPointPredictor::~LearnedPointPredictor() = default;

bool LearnedPointPredictor::uses_maps() const { return impl_->net->config.uses_maps(); }

Eigen::Vector2d LearnedPointPredictor::predict(const Observation& o, const BeliefMaps* beliefs) {
  c10::InferenceMode inference;
  nets::PointNet& net = impl_->net;
  require(!net->config.uses_maps() || beliefs, "this point predictor needs belief maps");
  require(!net->config.uses_maps() || beliefs->size == kCropCells,
          "the point predictor needs " + std::to_string(kCropCells) + " x " +
              std::to_string(kCropCells) + " belief maps");
  const torch::Tensor target =
      torch::full({1}, static_cast<int64_t>(index_of(o.target)), torch::kLong);
  const torch::Tensor maps =
      net->config.uses_maps() ? nets::target_maps(maps_tensor(*beliefs), target) : torch::Tensor();
  const torch::Tensor out = net->point(net->forward(image_tensor(o), maps, target));
  const Eigen::Vector2d ahead_right(out[0][0].item<float>(), out[0][1].item<float>());
  return from_agent_frame(o.gps, o.compass, ahead_right);
}

void check_model_file(const std::string& path, const std::string& kind) {
  if (kind == "mapper")
    cached(path, &nets::load_mapper);
  else
    cached(path, &nets::load_point);
}

bool point_model_uses_maps(const std::string& path) {
  return cached(path, &nets::load_point)->config.uses_maps();
}

}  // namespace unscene
