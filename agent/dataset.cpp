#include "agent/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "agent/evidence_map.h"
#include "agent/mapper.h"
#include "agent/presets.h"
#include "sim/env.h"
#include "sim/episode_frame.h"
#include "sim/episode_generator.h"
#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/io.h"

namespace unscene {
namespace {

constexpr char kMagic[] = "USTRAJ4\n";         // format 3 with every step's P_GT and aim point
constexpr char kFormat3Magic[] = "USTRAJ3\n";  // the points only per trajectory
constexpr char kFormat2Magic[] = "USTRAJ2\n";  // no geometry
constexpr char kOldMagic[] = "USTRAJ1\n";
constexpr size_t kMapBytes = 3 * kCropCells * kCropCells;
constexpr size_t kCropBytes = kCropCells * kCropCells / 4;
constexpr size_t kViewColourBytes = kViewColourChannels * kCropCells * kCropCells;

class Writer {
 public:
  template <typename T>
  void put(T value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void put(const std::string& s) {
    put<uint32_t>(static_cast<uint32_t>(s.size()));
    bytes_ += s;
  }
  void put(const uint8_t* data, size_t n) { bytes_.append(reinterpret_cast<const char*>(data), n); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}
  template <typename T>
  T get() {
    T value;
    std::memcpy(&value, take(sizeof value), sizeof value);
    return value;
  }
  std::string get_string() {
    const uint32_t n = get<uint32_t>();
    if (n > 4096) fail("a name longer than 4096 bytes");
    return std::string(take(n), n);
  }
  const char* take(size_t n) {
    if (at_ + n > bytes_.size()) fail("truncated");
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(source_ + ": " + what + " at byte " + std::to_string(at_));
  }

 private:
  const std::string& bytes_;
  std::string source_;
  size_t at_ = 0;
};

void pack_crop(const std::vector<uint8_t>& crop, Writer& w) {
  uint8_t packed[kCropBytes] = {};
  for (size_t i = 0; i < crop.size(); ++i) packed[i / 4] |= (crop[i] & 3) << (2 * (i % 4));
  w.put(packed, kCropBytes);
}

std::vector<uint8_t> unpack_crop(const char* packed, Reader& r) {
  std::vector<uint8_t> crop(kCropCells * kCropCells);
  for (size_t i = 0; i < crop.size(); ++i) {
    crop[i] = (static_cast<uint8_t>(packed[i / 4]) >> (2 * (i % 4))) & 3;
    if (crop[i] > 2) r.fail("a crop cell of class 3");
  }
  return crop;
}

}  // namespace

size_t TrainingData::step_count() const {
  size_t n = 0;
  for (const Trajectory& t : trajectories) n += t.steps.size();
  return n;
}

namespace {

// The box filter of the models' inputs: `channels` values a pixel, each the mean of
// value(pixel index, channel) over its block of the observation's image, times `scale`,
// rounded.
template <typename Value>
std::vector<uint8_t> block_means(const Observation& o, int channels, double scale, Value value) {
  const int n = kModelImageSize;
  std::vector<uint8_t> out(static_cast<size_t>(n) * n * channels);
  std::vector<double> sum(channels);
  for (int y = 0; y < n; ++y) {
    const int y0 = y * o.height / n, y1 = (y + 1) * o.height / n;
    for (int x = 0; x < n; ++x) {
      const int x0 = x * o.width / n, x1 = (x + 1) * o.width / n;
      std::fill(sum.begin(), sum.end(), 0.0);
      for (int yy = y0; yy < y1; ++yy)
        for (int xx = x0; xx < x1; ++xx)
          for (int c = 0; c < channels; ++c)
            sum[c] += value(static_cast<size_t>(yy) * o.width + xx, c);
      const double area = (y1 - y0) * (x1 - x0);
      for (int c = 0; c < channels; ++c)
        out[(static_cast<size_t>(y) * n + x) * channels + c] =
            static_cast<uint8_t>(std::lround(scale * sum[c] / area));
    }
  }
  return out;
}

}  // namespace

std::vector<uint8_t> model_image(const Observation& o) {
  const int n = kModelImageSize;
  require(o.width >= n && o.height >= n && !o.rgb.empty(),
          "the models need an RGB view of at least 64 x 64 pixels");
  return block_means(o, 3, 1, [&](size_t pixel, int c) { return o.rgb[pixel * 3 + c]; });
}

std::vector<uint8_t> model_depth(const Observation& o) {
  const int n = kModelImageSize;
  require(
      o.width >= n && o.height >= n && o.depth.size() == static_cast<size_t>(o.width) * o.height,
      "the segmenter needs a depth view of at least 64 x 64 pixels");
  return block_means(o, 1, 255,
                     [&](size_t pixel, int) { return std::clamp(o.depth[pixel], 0.f, 1.f); });
}

namespace {

// The start of a trajectory of `e`: its ids, target and the start's P_GT and aim point.
Trajectory trajectory_of(const Episode& e) {
  Trajectory t;
  t.house_id = e.scene_id;
  t.episode_id = e.episode_id;
  t.target = e.target;
  t.goal = EpisodeFrame(e.start_pose()).from_world(e.goal_position());
  t.aim = EpisodeFrame(e.start_pose()).from_world(e.aim_position);
  return t;
}

// What the models see at one step, and its ground-truth crops.
TrainingStep model_step(const Observation& o, const Env& env) {
  TrainingStep s;
  s.rgb = model_image(o);
  s.previous_action = o.previous_action ? static_cast<int>(*o.previous_action) : -1;
  s.gps = o.gps;
  s.compass = o.compass;
  s.crops = env.ground_truth().ego_crops(env.pose());
  ViewCells view = project_view(o.rgb, o.depth, o.width, o.height, kCropCells);
  s.geometry = std::move(view.geometry);
  s.colour = std::move(view.colour);
  return s;
}

// The target type's belief maps, as probabilities scaled to 0..255.
std::vector<uint8_t> target_maps(const BeliefMaps& maps, RoomType target) {
  require(maps.size == kCropCells, "the mapper's belief maps are not 64 x 64");
  std::vector<uint8_t> out(kMapBytes);
  const float* p = maps.probability.data() + static_cast<size_t>(index_of(target)) * kMapBytes;
  for (size_t i = 0; i < kMapBytes; ++i)
    out[i] = static_cast<uint8_t>(std::lround(std::clamp(p[i], 0.f, 1.f) * 255));
  return out;
}

}  // namespace

Trajectory record_shortest_path(const House& house, const Episode& e, Sensors& sensors,
                                Mapper* mapper) {
  Env env(house, &sensors);
  Observation o = env.reset(e);
  auto agent = make_agent({"shortest-path", "oracle"}, env.ground_truth(), 0);
  agent->reset(o);
  if (mapper) mapper->reset();
  Trajectory t = trajectory_of(e);
  while (!env.done()) {
    TrainingStep s = model_step(o, env);
    if (mapper) s.maps = target_maps(mapper->update(o), e.target);
    t.steps.push_back(std::move(s));
    o = env.step(agent->act(o));
  }
  return t;
}

Trajectory record_agent_episode(const House& house, const Episode& e, Sensors& sensors,
                                const AgentOptions& options, uint64_t seed, bool record_maps) {
  Env env(house, &sensors);
  Observation o = env.reset(e);
  auto agent = make_agent(options, env.ground_truth(), seed);
  agent->reset(o);
  const TargetLocator locator(house, e.target);
  const EpisodeFrame frame(e.start_pose());
  Trajectory t = trajectory_of(e);
  while (!env.done()) {
    TrainingStep s = model_step(o, env);
    if (const std::optional<TargetPoints> here = locator.from(env.pose().position)) {
      s.goal = frame.from_world(here->goal);
      s.aim = frame.from_world(here->aim);
    } else {  // no room of the type reachable from here: the episode's own
      s.goal = t.goal;
      s.aim = t.aim;
    }
    const Action action = agent->act(o);
    if (record_maps) {
      const AgentDebug debug = agent->debug();  // the maps it acted on, made from `o`
      require(debug.beliefs.has_value(), options.preset + " has no belief maps to record");
      s.maps = target_maps(*debug.beliefs, e.target);
    }
    t.steps.push_back(std::move(s));
    o = env.step(action);
  }
  return t;
}

namespace {

void put_step(const Trajectory& t, const TrainingStep& s, TrainingFlags flags, Writer& w) {
  require(s.rgb.size() == kModelImageSize * kModelImageSize * 3,
          "a step's image has the wrong size");
  w.put<int8_t>(static_cast<int8_t>(s.previous_action));
  w.put<float>(static_cast<float>(s.gps.x()));
  w.put<float>(static_cast<float>(s.gps.y()));
  w.put<float>(static_cast<float>(s.compass));
  if (flags.has_step_points) {  // a step without its own points has its trajectory's
    for (const Eigen::Vector2d& p : {t.goal_at(s), t.aim_at(s)}) {
      w.put<float>(static_cast<float>(p.x()));
      w.put<float>(static_cast<float>(p.y()));
    }
  }
  w.put(s.rgb.data(), s.rgb.size());
  for (const auto& crop : s.crops) pack_crop(crop, w);
  if (flags.has_geometry) {
    require(s.geometry.size() == kCropCells * kCropCells && s.colour.size() == kViewColourBytes,
            "a step's view cells have the wrong size");
    pack_crop(s.geometry, w);
    w.put(s.colour.data(), s.colour.size());
  }
  if (flags.has_maps) {
    require(s.maps.size() == kMapBytes, "a step's recorded maps have the wrong size");
    w.put(s.maps.data(), s.maps.size());
  }
}

}  // namespace

TrainingDataWriter::TrainingDataWriter(const std::filesystem::path& dir, TrainingFlags flags,
                                       size_t trajectories)
    : dir_(dir), flags_(flags), expected_(trajectories) {
  require(!flags.has_step_points || flags.has_geometry,
          "steps with their own points need their geometry (format 4)");
  require(trajectories <= std::numeric_limits<uint32_t>::max(), "too many trajectories");
  std::error_code ec;
  made_dir_ = !std::filesystem::exists(dir, ec);
  make_directories(dir);
  file_.emplace(dir / "trajectories.bin.gz");
  Writer w;
  w.bytes() = flags.has_step_points ? kMagic : flags.has_geometry ? kFormat3Magic : kFormat2Magic;
  w.put<uint8_t>(flags.has_maps ? 1 : 0);
  w.put<uint32_t>(static_cast<uint32_t>(trajectories));
  file_->write(w.bytes());
}

TrainingDataWriter::~TrainingDataWriter() {
  if (!file_) return;  // finished
  file_.reset();       // removes the temporary file
  std::error_code ignored;
  if (made_dir_ && std::filesystem::is_empty(dir_, ignored)) std::filesystem::remove(dir_, ignored);
}

void TrainingDataWriter::add(const Trajectory& t) {
  require(file_.has_value(), "a trajectory added after the data was finished");
  require(added_ < expected_, "more trajectories than the data's header counts");
  Writer w;
  w.put(t.house_id);
  w.put(t.episode_id);
  w.put<int32_t>(index_of(t.target));
  w.put<float>(static_cast<float>(t.goal.x()));
  w.put<float>(static_cast<float>(t.goal.y()));
  w.put<float>(static_cast<float>(t.aim.x()));
  w.put<float>(static_cast<float>(t.aim.y()));
  w.put<uint32_t>(static_cast<uint32_t>(t.steps.size()));
  for (const TrainingStep& s : t.steps) put_step(t, s, flags_, w);
  file_->write(w.bytes());
  ++added_;
  steps_ += t.steps.size();
}

void TrainingDataWriter::finish(const std::string& manifest_json) {
  require(file_.has_value(), "the data was finished twice");
  require(added_ == expected_, "fewer trajectories than the data's header counts");
  file_->commit();
  file_.reset();
  // The manifest last: a directory with one is complete.
  write_file_atomic(dir_ / "manifest.json", manifest_json);
}

void write_training_data(const std::filesystem::path& dir, const TrainingData& data,
                         const std::string& manifest_json) {
  TrainingDataWriter writer(dir, data, data.trajectories.size());
  for (const Trajectory& t : data.trajectories) writer.add(t);
  writer.finish(manifest_json);
}

TrainingData read_training_data(const std::filesystem::path& dir) {
  const auto manifest = dir / "manifest.json";
  const auto file = dir / "trajectories.bin.gz";
  std::error_code ec;
  if (!std::filesystem::exists(manifest, ec))
    throw Error(manifest.string() + ": missing (not a finished `unscene train collect` directory)");
  // Training data is the one file past the default bound: 36,416 steps are 1.1 GB.
  const std::string bytes =
      gzip_decompress(read_file(file), file.string(), std::numeric_limits<size_t>::max());
  Reader r(bytes, file.string());
  if (bytes.compare(0, sizeof kOldMagic - 1, kOldMagic) == 0)
    r.fail(
        "trajectories of format 1 (no aim point): collect them again with `unscene train collect`");
  TrainingData data;
  const auto starts_with = [&](const char* magic) { return bytes.compare(0, 8, magic) == 0; };
  data.has_step_points = starts_with(kMagic);
  data.has_geometry = data.has_step_points || starts_with(kFormat3Magic);
  if (!data.has_geometry && !starts_with(kFormat2Magic)) r.fail("not an unscene trajectory file");
  r.take(sizeof kMagic - 1);
  const uint8_t has_maps = r.get<uint8_t>();
  if (has_maps > 1) r.fail("a maps flag other than 0 or 1");
  data.has_maps = has_maps == 1;
  const uint32_t count = r.get<uint32_t>();
  for (uint32_t i = 0; i < count; ++i) {
    Trajectory t;
    t.house_id = r.get_string();
    t.episode_id = r.get_string();
    const int target = r.get<int32_t>();
    if (target < 0 || target >= kNumTargetTypes) r.fail("a target type out of range");
    t.target = static_cast<RoomType>(target);
    t.goal.x() = r.get<float>();
    t.goal.y() = r.get<float>();
    t.aim.x() = r.get<float>();
    t.aim.y() = r.get<float>();
    if (!t.goal.allFinite() || !t.aim.allFinite()) r.fail("a point that is not finite");
    const uint32_t steps = r.get<uint32_t>();
    if (steps > 100000) r.fail("an episode of over 100000 steps");
    t.steps.resize(steps);
    for (TrainingStep& s : t.steps) {
      s.previous_action = r.get<int8_t>();
      if (s.previous_action < -1 || s.previous_action > 3) r.fail("an action out of range");
      s.gps.x() = r.get<float>();
      s.gps.y() = r.get<float>();
      s.compass = r.get<float>();
      if (data.has_step_points) {
        for (std::optional<Eigen::Vector2d>* p : {&s.goal, &s.aim}) {
          const float x = r.get<float>(), y = r.get<float>();
          *p = Eigen::Vector2d(x, y);
        }
        if (!s.goal->allFinite() || !s.aim->allFinite()) r.fail("a point that is not finite");
      }
      const size_t n = kModelImageSize * kModelImageSize * 3;
      const char* rgb = r.take(n);
      s.rgb.assign(rgb, rgb + n);
      for (auto& crop : s.crops) crop = unpack_crop(r.take(kCropBytes), r);
      if (data.has_geometry) {
        s.geometry = unpack_crop(r.take(kCropBytes), r);
        const char* colour = r.take(kViewColourBytes);
        s.colour.assign(colour, colour + kViewColourBytes);
      }
      if (data.has_maps) {
        const char* maps = r.take(kMapBytes);
        s.maps.assign(maps, maps + kMapBytes);
      }
    }
    data.trajectories.push_back(std::move(t));
  }
  if (!r.done()) r.fail("trailing bytes");
  return data;
}

}  // namespace unscene
