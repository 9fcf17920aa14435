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
  if (s.contains("plan")) {
    const json& plan = s.at("plan");
    if (!plan.is_array() || plan.size() > kMaxPlanPoints)
      f.fail("field 'plan' must be a list of at most " + std::to_string(kMaxPlanPoints) +
             " positions");
    for (const json& p : plan) {
      const json wrapped = {{"plan", p}};  // each point checked as a position is
      const Fields point{wrapped, where};
      step.plan.push_back(point.position("plan"));
    }
  }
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
    if (!s.plan.empty()) {
      json plan = json::array();
      for (const Vec3& p : s.plan) plan.push_back(vec3_json(p));
      line["plan"] = plan;
    }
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
  if (r.topdown)
    j["topdown"] = {{"file", r.topdown->file},
                    {"origin", {r.topdown->origin_x, r.topdown->origin_z}},
                    {"metres_per_cell", r.topdown->metres_per_cell}};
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
  if (j.contains("topdown") && !j.at("topdown").is_null()) {
    const json& t = j.at("topdown");
    const Fields tf{t, source + ": topdown"};
    if (!t.is_object()) tf.fail("must be an object");
    RecordedTopDown d;
    d.file = tf.string("file");
    if (d.file.empty() || d.file.size() > 64 ||
        d.file.find_first_not_of(
            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") !=
            std::string::npos ||
        d.file.find("..") != std::string::npos)
      tf.fail("field 'file' must be a plain file name in the episode's directory");
    const json& origin = tf.at("origin");
    if (!origin.is_array() || origin.size() != 2 || !origin[0].is_number() ||
        !origin[1].is_number())
      tf.fail("field 'origin' must be [x, z]");
    d.origin_x = origin[0].get<double>();
    d.origin_z = origin[1].get<double>();
    if (!std::isfinite(d.origin_x) || !std::isfinite(d.origin_z) || std::abs(d.origin_x) > 1e4 ||
        std::abs(d.origin_z) > 1e4)
      tf.fail("field 'origin' out of range");
    d.metres_per_cell = tf.number("metres_per_cell", 0.005, 1.0);
    r.topdown = d;
  }
  return r;
}

std::string step_png(int step) {
  char name[32];
  std::snprintf(name, sizeof name, "%04d.png", step);
  return name;
}

TopDownMaps load_recorded_topdown(const fs::path& episode_dir, const RecordedTopDown& topdown,
                                  const RecordFileReader& read) {
  const fs::path path = episode_dir / topdown.file;
  std::optional<std::string> bytes;
  if (read) {
    bytes = read(path);
  } else {
    std::error_code ec;
    if (fs::exists(path, ec)) bytes = read_file(path);
  }
  const std::string where = path.string();
  if (!bytes) throw Error(where + ": cannot read: " + std::strerror(ENOENT));
  // NPY 1.0/2.0: magic, version, header length, a Python dict, the data (C order).
  const std::string& b = *bytes;
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) throw Error(where + ": not an NPY file");
  const int major = static_cast<unsigned char>(b[6]);
  size_t header_len = 0, at = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(b[8]) | (static_cast<unsigned char>(b[9]) << 8);
    at = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) throw Error(where + ": truncated NPY header");
    for (int i = 0; i < 4; ++i)
      header_len |= size_t{static_cast<unsigned char>(b[8 + i])} << (8 * i);
    at = 12;
  } else {
    throw Error(where + ": NPY version " + std::to_string(major) + " is not supported");
  }
  if (at + header_len > b.size()) throw Error(where + ": truncated NPY header");
  const std::string header = b.substr(at, header_len);
  at += header_len;
  auto value_of = [&](const std::string& key) {
    const size_t k = header.find("'" + key + "'");
    if (k == std::string::npos) throw Error(where + ": NPY header has no '" + key + "'");
    const size_t colon = header.find(':', k);
    return header.substr(colon + 1);
  };
  const std::string descr = value_of("descr");
  if (descr.find("'|u1'") == std::string::npos && descr.find("'u1'") == std::string::npos &&
      descr.find("'<u1'") == std::string::npos)
    throw Error(where + ": the map must be uint8 (descr '|u1')");
  const std::string order = value_of("fortran_order");
  if (order.find("False") != order.find_first_not_of(' '))
    throw Error(where + ": the map must be in C order (fortran_order False)");
  const std::string shape = value_of("shape");
  long rows = 0, cols = 0;
  if (std::sscanf(shape.c_str(), " (%ld, %ld)", &rows, &cols) != 2 || rows < 1 || cols < 1 ||
      rows > 8192 || cols > 8192)
    throw Error(where + ": the map's shape must be (rows, cols), each 1 to 8192");
  if (b.size() - at != static_cast<size_t>(rows * cols))
    throw Error(where + ": " + std::to_string(b.size() - at) + " bytes of data for a " +
                std::to_string(rows) + " x " + std::to_string(cols) + " map");
  TopDownMaps maps;
  maps.grid.origin_x = topdown.origin_x;
  maps.grid.origin_z = topdown.origin_z;
  maps.grid.metres_per_cell = topdown.metres_per_cell;
  maps.grid.rows = static_cast<int>(rows);
  maps.grid.cols = static_cast<int>(cols);
  const size_t n = static_cast<size_t>(rows * cols);
  maps.navigable.assign(n, 0);
  maps.room.assign(n, -1);
  std::array<int, kNumRoomTypes> room_of_type;
  room_of_type.fill(-1);
  for (size_t i = 0; i < n; ++i) {
    const int v = static_cast<unsigned char>(b[at + i]);
    if (v == 255) continue;
    const int type = v >= 128 ? v - 128 : v;
    if (type >= kNumRoomTypes)
      throw Error(where + ": cell " + std::to_string(i) + " holds " + std::to_string(v) +
                  " (a room type 0-10, 128 + a type, or 255 outside)");
    if (room_of_type[type] < 0) {
      room_of_type[type] = static_cast<int>(maps.room_types.size());
      maps.room_types.push_back(static_cast<RoomType>(type));
    }
    maps.room[i] = static_cast<int16_t>(room_of_type[type]);
    maps.navigable[i] = v < 128;
  }
  return maps;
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
