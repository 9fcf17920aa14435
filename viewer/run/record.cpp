#include "viewer/run/record.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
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
constexpr const char* kRecordFormat = "unscene.episode";
constexpr int kRecordVersion = 1;
// Records describe poses in a house: plans keep every coordinate within 1e4 m
// (docs/formats.md). A step at 1e9 m once kept `render` drawing one line for minutes.
constexpr double kMaxCoordinateM = 1e4;
constexpr int kMaxSteps = 100000;
constexpr uint32_t kBeliefVersion = 1;
// Probabilities are stored in 1/63 steps (6 bits): finer than any picture needs, and it
// halves the compressed size of a noisy decoder's output against 8 bits.
constexpr float kLevels = 63.0f;

json vec3_json(const Vec3& v) {
  return json::array({round_to(v.x(), 4), round_to(v.y(), 4), round_to(v.z(), 4)});
}
json optional_vec3(const std::optional<Vec3>& v) { return v ? vec3_json(*v) : json(nullptr); }

// Field reads for records that throw a one-line Error: `where` names the file and the line
// (or the object) and is prefixed to the problem.
struct Fields {
  const json& j;
  std::string where;

  [[noreturn]] void fail(const std::string& problem) const { throw Error(where + ": " + problem); }
  const json& at(const char* key) const {
    if (!j.is_object()) fail("expected a JSON object");
    const auto it = j.find(key);
    if (it == j.end()) fail(std::string("missing field '") + key + "'");
    return *it;
  }
  double number(const char* key, double lo, double hi) const {
    const json& v = at(key);
    if (!v.is_number()) fail(std::string("field '") + key + "' must be a number");
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi))
      fail(std::string("field '") + key + "' = " + v.dump() + " is out of range [" + text(lo) +
           ", " + text(hi) + "]");
    return d;
  }
  std::optional<double> optional_number(const char* key, double lo, double hi) const {
    if (at(key).is_null()) return std::nullopt;
    return number(key, lo, hi);
  }
  long long integer(const char* key, long long lo, long long hi) const {
    const json& v = at(key);
    if (!v.is_number_integer()) fail(std::string("field '") + key + "' must be an integer");
    const long long i = v.get<long long>();
    if (i < lo || i > hi)
      fail(std::string("field '") + key + "' = " + std::to_string(i) + " is out of range [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return i;
  }
  bool boolean(const char* key) const {
    const json& v = at(key);
    if (!v.is_boolean()) fail(std::string("field '") + key + "' must be true or false");
    return v.get<bool>();
  }
  std::string string(const char* key) const {
    const json& v = at(key);
    if (!v.is_string()) fail(std::string("field '") + key + "' must be a string");
    return v.get<std::string>();
  }
  std::optional<Vec3> optional_position(const char* key) const {
    const json& v = at(key);
    if (v.is_null()) return std::nullopt;
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
      fail(std::string("field '") + key + "' must be [x, y, z]");
    const Vec3 p(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxCoordinateM)
      fail(std::string("field '") + key + "' = " + v.dump() +
           " is out of range (|x|, |y|, |z| <= " + text(kMaxCoordinateM) + " m)");
    return p;
  }
  Vec3 position(const char* key) const {
    if (at(key).is_null()) fail(std::string("field '") + key + "' must be [x, y, z]");
    return *optional_position(key);
  }
  std::optional<RoomType> optional_room(const char* key) const {
    if (at(key).is_null()) return std::nullopt;
    const std::string name = string(key);
    const auto type = parse_room_type(name);
    if (!type) fail(std::string("field '") + key + "': unknown room type '" + name + "'");
    return type;
  }
  static std::string text(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }
};

json parse_json(const std::string& text, const std::string& where) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    const std::string what = e.what();
    throw Error(where + ": not valid JSON: " + what.substr(what.find("] ") + 2));
  }
}

EpisodeMetrics read_metrics(const json& j, const std::string& where) {
  const Fields f{j, where};
  EpisodeMetrics m;
  m.success = f.boolean("success");
  m.spl = f.number("spl", 0, 1);
  m.path_length = f.number("path_length", 0, 1e6);
  m.geodesic_distance = f.number("geodesic_distance", 0, 1e6);
  m.final_distance = f.optional_number("final_distance", 0, 1e6).value_or(kUnreachable);
  m.steps = static_cast<int>(f.integer("steps", 0, kMaxSteps));
  m.collisions = static_cast<int>(f.integer("collisions", 0, kMaxSteps));
  m.called_stop = f.boolean("called_stop");
  m.stopped_in = f.optional_room("stopped_in");
  const std::string outcome = f.string("outcome");
  bool known = false;
  for (int o = 0; o < kNumOutcomes; ++o)
    if (name_of(static_cast<Outcome>(o)) == outcome)
      m.outcome = static_cast<Outcome>(o), known = true;
  if (!known) f.fail("unknown outcome '" + outcome + "'");
  if (j.contains("point_error")) m.point_error = f.optional_number("point_error", 0, 1e6);
  if (j.contains("error")) m.agent_error = f.string("error");
  if (j.contains("map_confusion") && !j.at("map_confusion").is_null()) {
    const json& c = j.at("map_confusion");
    std::array<int64_t, 9> counts{};
    if (!c.is_array() || c.size() != 9) f.fail("field 'map_confusion' must be 9 counts");
    for (size_t k = 0; k < 9; ++k) {
      if (!c[k].is_number_integer() || c[k].get<int64_t>() < 0)
        f.fail("field 'map_confusion' must be 9 counts");
      counts[k] = c[k].get<int64_t>();
    }
    m.map_confusion = counts;
  }
  return m;
}

// One line of steps.jsonl; `index` is its position among the steps, which `t` must equal.
StepRecord read_step(const json& s, int index, const std::string& where) {
  const Fields f{s, where};
  StepRecord step;
  step.t = static_cast<int>(f.integer("t", 0, kMaxSteps));
  if (step.t != index)
    f.fail("field 't' = " + std::to_string(step.t) + ", expected " + std::to_string(index) +
           " (steps count up from 0, one a line)");
  step.pose.position = f.position("position");
  step.pose.yaw = f.number("yaw", -1e3, 1e3);
  const json& action = f.at("action");
  if (action.is_null()) {
    if (step.t != 0) f.fail("field 'action' is null after the start");
  } else {
    const std::string name = f.string("action");
    step.action = parse_action(name);
    if (!step.action)
      f.fail("unknown action '" + name + "' (known: MOVE_FORWARD, TURN_LEFT, TURN_RIGHT, STOP)");
    if (step.t == 0) f.fail("the start (t = 0) has an action");
  }
  step.collided = f.boolean("collided");
  step.geodesic_distance = f.optional_number("geodesic_distance", 0, 1e6).value_or(kUnreachable);
  step.room_type = f.optional_room("room_type");
  step.predicted_point = f.optional_position("predicted_point");
  step.waypoint = f.optional_position("waypoint");
  if (s.contains("map_iou")) step.map_iou = f.optional_number("map_iou", 0, 100);
  if (s.contains("scalars")) {
    const json& scalars = s.at("scalars");
    if (!scalars.is_object() || scalars.size() > kMaxScalars)
      f.fail("field 'scalars' must be an object of at most " + std::to_string(kMaxScalars) +
             " numbers");
    for (const auto& [name, value] : scalars.items()) {
      if (name.empty() || name.size() > 64)
        f.fail("field 'scalars': a name must have 1 to 64 characters");
      if (!value.is_number() || !std::isfinite(value.get<double>()))
        f.fail("field 'scalars': '" + name + "' is not a finite number");
      step.scalars.emplace_back(name, value.get<double>());
    }
  }
  return step;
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
      {"map_miou",
       m.map_confusion ? json(round_to(confusion_miou(*m.map_confusion), 3)) : json(nullptr)},
      {"map_confusion", m.map_confusion ? json(*m.map_confusion) : json(nullptr)}};
  if (m.agent_error) j["error"] = *m.agent_error;
  return j.dump();
}

EpisodeMetrics metrics_from_json_line(const std::string& line, const std::string& where) {
  return read_metrics(parse_json(line, where), where);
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
    if (!s.scalars.empty()) {
      json scalars = json::object();
      for (const auto& [name, value] : s.scalars) scalars[name] = value;
      line["scalars"] = scalars;
    }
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
    const size_t plane = static_cast<size_t>(size) * size;
    const std::string bytes = gzip_decompress(in.substr(at, length), source,
                                              static_cast<size_t>(kNumTargetTypes) * 2 * plane);
    at += length;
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
  json j = {{"format", kRecordFormat},
            {"version", kRecordVersion},
            {"renderer", r.renderer},
            {"metrics", json::parse(metrics_line)},
            {"episodes", episodes["episodes"]}};
  write_file_atomic(dir / "episode.json", j.dump() + "\n");
}

EpisodeRecord parse_episode_file(const std::string& text, const std::string& source) {
  EpisodeRecord r;
  const json j = parse_json(text, source);
  const Fields f{j, source};
  const json& format = f.at("format");
  if (!format.is_string() || format.get<std::string>() != kRecordFormat)
    f.fail(std::string("not an unscene episode record (format must be '") + kRecordFormat + "')");
  const long long version = f.integer("version", 0, 1 << 30);
  if (version != kRecordVersion)
    f.fail("unsupported record version " + std::to_string(version) + " (expected " +
           std::to_string(kRecordVersion) + ")");
  const auto episodes = episodes_from_json(text, source);
  if (episodes.size() != 1) throw Error(source + ": expected one episode");
  r.episode = episodes[0];
  r.renderer = f.string("renderer");
  if (r.renderer != "gl" && r.renderer != "embree")
    f.fail("field 'renderer' must be gl or embree, not '" + r.renderer + "'");
  r.metrics = read_metrics(f.at("metrics"), source + ": metrics");
  return r;
}

std::vector<StepRecord> parse_steps(const std::string& text, const std::string& source) {
  std::vector<StepRecord> steps;
  size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    const std::string line =
        text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    start = end == std::string::npos ? text.size() : end + 1;
    ++line_number;
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(line_number);
    if (static_cast<int>(steps.size()) > kMaxSteps) throw Error(where + ": too many steps");
    steps.push_back(read_step(parse_json(line, where), static_cast<int>(steps.size()), where));
  }
  if (steps.empty()) throw Error(source + ": no steps");
  return steps;
}

EpisodeRecord load_record(const fs::path& dir) {
  return load_record(dir, [](const fs::path& path) -> std::optional<std::string> {
    std::error_code ec;
    if (!fs::exists(path, ec)) return std::nullopt;
    return read_file(path);
  });
}

EpisodeRecord load_record(const fs::path& dir, const RecordFileReader& read) {
  auto required = [&](const fs::path& path) {
    std::optional<std::string> bytes = read(path);
    if (!bytes) throw Error(path.string() + ": cannot read: " + std::strerror(ENOENT));
    return std::move(*bytes);
  };
  const fs::path episode_path = dir / "episode.json";
  EpisodeRecord r = parse_episode_file(required(episode_path), episode_path.string());
  const fs::path steps_path = dir / "steps.jsonl";
  r.steps = parse_steps(required(steps_path), steps_path.string());
  const fs::path beliefs_path = dir / "beliefs.bin";
  if (const std::optional<std::string> beliefs = read(beliefs_path)) {
    r.beliefs = decode_beliefs(*beliefs, beliefs_path.string());
    if (r.beliefs.size() != r.steps.size())
      throw Error(beliefs_path.string() + ": step count differs from steps.jsonl");
  }
  return r;
}

}  // namespace unscene
