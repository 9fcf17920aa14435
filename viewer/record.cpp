#include "viewer/record.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>

#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/io.h"
#include "sim/rounding.h"

namespace unscene {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr char kBeliefMagic[4] = {'U', 'S', 'B', 'M'};
constexpr uint32_t kBeliefVersion = 1;
// Probabilities are stored in 1/63 steps (6 bits): finer than any picture needs, and it
// halves the compressed size of a noisy decoder's output against 8 bits.
constexpr float kLevels = 63.0f;

json vec3_json(const Vec3& v) {
  return json::array({round_to(v.x(), 4), round_to(v.y(), 4), round_to(v.z(), 4)});
}
json optional_vec3(const std::optional<Vec3>& v) { return v ? vec3_json(*v) : json(nullptr); }

std::optional<Vec3> read_optional_vec3(const json& j) {
  if (j.is_null()) return std::nullopt;
  return Vec3(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>());
}

void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
uint32_t get_u32(const std::string& in, size_t& at, const std::string& source) {
  if (at + 4 > in.size()) throw Error(source + ": truncated belief maps");
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<uint32_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  at += 4;
  return v;
}

json number_or_null(double v) { return std::isfinite(v) ? json(round_to(v, 4)) : json(nullptr); }

char quantise(float p) {
  return static_cast<char>(static_cast<uint8_t>(std::lround(kLevels * std::clamp(p, 0.0f, 1.0f))));
}

}  // namespace

std::string metrics_to_json_line(const std::string& episode_id, const std::string& scene_id,
                                 RoomType target, const EpisodeMetrics& m) {
  json j = {
      {"episode_id", episode_id},
      {"scene_id", scene_id},
      {"target_room_type", std::string(name_of(target))},
      {"success", m.success},
      {"spl", round_to(m.spl, 4)},
      {"path_length", round_to(m.path_length, 4)},
      {"geodesic_distance", round_to(m.geodesic_distance, 4)},
      {"final_distance", number_or_null(m.final_distance)},
      {"steps", m.steps},
      {"collisions", m.collisions},
      {"called_stop", m.called_stop},
      {"stopped_in", m.stopped_in ? json(std::string(name_of(*m.stopped_in))) : json(nullptr)},
      {"outcome", std::string(name_of(m.outcome))},
      {"point_error", m.point_error ? json(round_to(*m.point_error, 4)) : json(nullptr)},
      {"map_miou", m.map_confusion ? json(round_to(confusion_miou(*m.map_confusion), 3)) : json(nullptr)},
      {"map_confusion", m.map_confusion ? json(*m.map_confusion) : json(nullptr)}};
  return j.dump();
}

EpisodeMetrics metrics_from_json_line(const std::string& line) {
  const json j = json::parse(line);
  EpisodeMetrics m;
  m.success = j.at("success").get<bool>();
  m.spl = j.at("spl").get<double>();
  m.path_length = j.at("path_length").get<double>();
  m.geodesic_distance = j.at("geodesic_distance").get<double>();
  m.final_distance =
      j.at("final_distance").is_null() ? kUnreachable : j.at("final_distance").get<double>();
  m.steps = j.at("steps").get<int>();
  m.collisions = j.at("collisions").get<int>();
  m.called_stop = j.at("called_stop").get<bool>();
  if (!j.at("stopped_in").is_null())
    m.stopped_in = parse_room_type(j.at("stopped_in").get<std::string>());
  const std::string outcome = j.at("outcome").get<std::string>();
  for (int o = 0; o < kNumOutcomes; ++o)
    if (name_of(static_cast<Outcome>(o)) == outcome) m.outcome = static_cast<Outcome>(o);
  if (j.contains("point_error") && j.at("point_error").is_number())
    m.point_error = j.at("point_error").get<double>();
  if (j.contains("map_confusion") && j.at("map_confusion").is_array())
    m.map_confusion = j.at("map_confusion").get<std::array<int64_t, 9>>();
  return m;
}

std::string steps_to_jsonl(const std::vector<StepRecord>& steps) {
  std::string out;
  for (const StepRecord& s : steps) {
    json line = {
        {"t", s.t},
        {"position", vec3_json(s.pose.position)},
        {"yaw", round_to(s.pose.yaw, 4)},
        {"action", s.action ? json(std::string(name_of(*s.action))) : json(nullptr)},
        {"collided", s.collided},
        {"geodesic_distance", std::isfinite(s.geodesic_distance)
                                  ? json(round_to(s.geodesic_distance, 4))
                                  : json(nullptr)},
        {"room_type", s.room_type ? json(std::string(name_of(*s.room_type))) : json(nullptr)},
        {"predicted_point", optional_vec3(s.predicted_point)},
        {"waypoint", optional_vec3(s.waypoint)},
        {"map_iou", s.map_iou ? json(round_to(*s.map_iou, 2)) : json(nullptr)}};
    out += line.dump() + "\n";
  }
  return out;
}

std::string encode_beliefs(const std::vector<std::optional<BeliefMaps>>& beliefs) {
  std::string out(kBeliefMagic, 4);
  put_u32(out, kBeliefVersion);
  put_u32(out, static_cast<uint32_t>(beliefs.size()));
  for (const auto& b : beliefs) {
    if (!b) {
      put_u32(out, 0);
      continue;
    }
    const size_t plane = static_cast<size_t>(b->size) * b->size;
    std::string bytes(static_cast<size_t>(kNumTargetTypes) * 2 * plane, '\0');
    // Per type two planes: P(inside the house) = p1 + p2, smooth and much the same for every
    // type, and P(type r) = p2, mostly zero. Both compress far better than p1 itself.
    for (int t = 0; t < kNumTargetTypes; ++t)
      for (size_t i = 0; i < plane; ++i) {
        const float p1 = b->probability[(static_cast<size_t>(t) * 3 + 1) * plane + i];
        const float p2 = b->probability[(static_cast<size_t>(t) * 3 + 2) * plane + i];
        bytes[(static_cast<size_t>(t) * 2) * plane + i] = quantise(p1 + p2);
        bytes[(static_cast<size_t>(t) * 2 + 1) * plane + i] = quantise(p2);
      }
    const std::string packed = gzip_compress(bytes);
    put_u32(out, static_cast<uint32_t>(b->size));
    put_u32(out, static_cast<uint32_t>(packed.size()));
    out += packed;
  }
  return out;
}

std::vector<std::optional<BeliefMaps>> decode_beliefs(const std::string& in,
                                                      const std::string& source) {
  if (in.size() < 12 || std::memcmp(in.data(), kBeliefMagic, 4) != 0)
    throw Error(source + ": not a belief map file");
  size_t at = 4;
  if (get_u32(in, at, source) != kBeliefVersion)
    throw Error(source + ": unsupported belief map version");
  const uint32_t steps = get_u32(in, at, source);
  std::vector<std::optional<BeliefMaps>> out;
  for (uint32_t s = 0; s < steps; ++s) {
    const uint32_t size = get_u32(in, at, source);
    if (size == 0) {
      out.push_back(std::nullopt);
      continue;
    }
    if (size > 1024) throw Error(source + ": belief map size out of range");
    const uint32_t length = get_u32(in, at, source);
    if (at + length > in.size()) throw Error(source + ": truncated belief maps");
    const std::string bytes = gzip_decompress(in.substr(at, length), source);
    at += length;
    const size_t plane = static_cast<size_t>(size) * size;
    if (bytes.size() != static_cast<size_t>(kNumTargetTypes) * 2 * plane)
      throw Error(source + ": belief maps of the wrong size");
    BeliefMaps b(static_cast<int>(size));
    for (int t = 0; t < kNumTargetTypes; ++t)
      for (size_t i = 0; i < plane; ++i) {
        const float inside =
            static_cast<uint8_t>(bytes[(static_cast<size_t>(t) * 2) * plane + i]) / kLevels;
        const float p2 =
            static_cast<uint8_t>(bytes[(static_cast<size_t>(t) * 2 + 1) * plane + i]) / kLevels;
        const float p1 = std::max(0.0f, inside - p2);
        b.probability[(static_cast<size_t>(t) * 3 + 1) * plane + i] = p1;
        b.probability[(static_cast<size_t>(t) * 3 + 2) * plane + i] = p2;
        b.probability[(static_cast<size_t>(t) * 3) * plane + i] = std::max(0.0f, 1.0f - p1 - p2);
      }
    out.push_back(std::move(b));
  }
  return out;
}

void save_record(const EpisodeRecord& r, const fs::path& dir, const std::string& metrics_line) {
  make_directories(dir);
  write_file_atomic(dir / "steps.jsonl", steps_to_jsonl(r.steps));
  const bool any_beliefs =
      std::any_of(r.beliefs.begin(), r.beliefs.end(), [](const auto& b) { return b.has_value(); });
  if (any_beliefs) write_file_atomic(dir / "beliefs.bin", encode_beliefs(r.beliefs));
  const json episodes = json::parse(episodes_to_json({r.episode}));
  json j = {{"renderer", r.renderer},
            {"metrics", json::parse(metrics_line)},
            {"episodes", episodes["episodes"]}};
  write_file_atomic(dir / "episode.json", j.dump() + "\n");
}

EpisodeRecord load_record(const fs::path& dir) {
  EpisodeRecord r;
  const fs::path episode_path = dir / "episode.json";
  const std::string text = read_file(episode_path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error&) {
    throw Error(episode_path.string() + ": not valid JSON");
  }
  const auto episodes = episodes_from_json(text, episode_path.string());
  if (episodes.size() != 1) throw Error(episode_path.string() + ": expected one episode");
  r.episode = episodes[0];
  if (!j.contains("renderer") || !j["renderer"].is_string())
    throw Error(episode_path.string() + ": missing field 'renderer'");
  r.renderer = j["renderer"].get<std::string>();
  if (!j.contains("metrics")) throw Error(episode_path.string() + ": missing field 'metrics'");
  r.metrics = metrics_from_json_line(j["metrics"].dump());

  const fs::path steps_path = dir / "steps.jsonl";
  const std::string steps = read_file(steps_path);
  size_t start = 0;
  int line_number = 0;
  while (start < steps.size()) {
    const size_t end = steps.find('\n', start);
    const std::string line =
        steps.substr(start, end == std::string::npos ? std::string::npos : end - start);
    start = end == std::string::npos ? steps.size() : end + 1;
    ++line_number;
    if (line.empty()) continue;
    try {
      const json s = json::parse(line);
      StepRecord step;
      step.t = s.at("t").get<int>();
      step.pose.position = *read_optional_vec3(s.at("position"));
      step.pose.yaw = s.at("yaw").get<double>();
      if (!s.at("action").is_null()) step.action = parse_action(s.at("action").get<std::string>());
      step.collided = s.at("collided").get<bool>();
      step.geodesic_distance = s.at("geodesic_distance").is_null()
                                   ? kUnreachable
                                   : s.at("geodesic_distance").get<double>();
      if (!s.at("room_type").is_null())
        step.room_type = parse_room_type(s.at("room_type").get<std::string>());
      step.predicted_point = read_optional_vec3(s.at("predicted_point"));
      step.waypoint = read_optional_vec3(s.at("waypoint"));
      if (s.contains("map_iou") && s.at("map_iou").is_number()) step.map_iou = s.at("map_iou").get<double>();
      r.steps.push_back(step);
    } catch (const json::exception& e) {
      throw Error(steps_path.string() + ": line " + std::to_string(line_number) + ": " + e.what());
    }
  }
  if (r.steps.empty()) throw Error(steps_path.string() + ": no steps");
  std::error_code ec;
  if (fs::exists(dir / "beliefs.bin", ec)) {
    r.beliefs = decode_beliefs(read_file(dir / "beliefs.bin"), (dir / "beliefs.bin").string());
    if (r.beliefs.size() != r.steps.size())
      throw Error((dir / "beliefs.bin").string() + ": step count differs from steps.jsonl");
  }
  return r;
}

}  // namespace unscene
