#include "viewer/run/run_files.h"

#include <nlohmann/json.hpp>

#include <cmath>

#include "sim/error.h"
#include "viewer/run/record.h"

namespace unscene {
namespace {

using json = nlohmann::ordered_json;

json parse_json(const std::string& text, const std::string& where) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    const std::string what = e.what();
    throw Error(where + ": not valid JSON: " + what.substr(what.find("] ") + 2));
  }
}

[[noreturn]] void fail(const std::string& where, const std::string& problem) {
  throw Error(where + ": " + problem);
}

const json& member(const json& object, const char* key, const std::string& where) {
  if (!object.is_object()) fail(where, "expected a JSON object");
  const auto it = object.find(key);
  if (it == object.end()) fail(where, std::string("missing field '") + key + "'");
  return *it;
}

std::string text(const json& object, const char* key, const std::string& where) {
  const json& v = member(object, key, where);
  if (!v.is_string()) fail(where, std::string("field '") + key + "' must be a string");
  return v.get<std::string>();
}

std::optional<std::string> optional_text(const json& object, const char* key,
                                         const std::string& where) {
  if (!object.contains(key)) return std::nullopt;
  return text(object, key, where);
}

double number(const json& object, const char* key, double lo, double hi, const std::string& where) {
  const json& v = member(object, key, where);
  if (!v.is_number()) fail(where, std::string("field '") + key + "' must be a number");
  const double d = v.get<double>();
  if (!(d >= lo && d <= hi))
    fail(where, std::string("field '") + key + "' = " + v.dump() + " is out of range");
  return d;
}

int count_of(const json& v, const std::string& key, const std::string& where) {
  // Unsigned first: a count beyond int64 must not wrap to a negative one.
  if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<uint64_t>() > 1u << 30) ||
      v.get<int64_t>() < 0 || v.get<int64_t>() > 1 << 30)
    fail(where, "field '" + key + "' must be a count in [0, 2^30]");
  return static_cast<int>(v.get<int64_t>());
}

int count(const json& object, const char* key, const std::string& where) {
  return count_of(member(object, key, where), key, where);
}

}  // namespace

RunFile parse_run_file(const std::string& text_in, const std::string& source) {
  const json j = parse_json(text_in, source);
  if (!j.is_object()) fail(source, "expected a JSON object");
  if (j.contains("format") && (!j["format"].is_string() || j["format"] != "unscene.run"))
    fail(source, "not an unscene run (format must be 'unscene.run')");
  if (j.contains("version") && (!j["version"].is_number_integer() || j["version"] != 1))
    fail(source, "unsupported run version " + j["version"].dump() + " (expected 1)");
  RunFile run;
  run.status = text(j, "status", source);
  if (run.status != "running" && run.status != "complete" && run.status != "failed")
    fail(source, "field 'status' must be running, complete or failed, not '" + run.status + "'");
  const json& config = member(j, "config", source);
  const std::string at = source + ": config";
  if (!config.is_object()) fail(at, "expected a JSON object");
  run.agent = optional_text(config, "agent", at);
  run.nav = optional_text(config, "nav", at);
  run.houses = optional_text(config, "houses", at);
  run.episodes = optional_text(config, "episodes", at);
  if (j.contains("episodes_total")) run.episodes_total = count(j, "episodes_total", source);
  if (j.contains("binding")) {
    const json& binding = j["binding"];
    if (!binding.is_object()) fail(source, "field 'binding' must be an object");
    run.binding.emplace();
    for (const auto& [field, value] : binding.items()) {
      if (!value.is_string()) fail(source, "binding field '" + field + "' must be a string");
      run.binding->emplace_back(field, value.get<std::string>());
    }
  }
  return run;
}

std::vector<MetricsLine> parse_metrics_lines(const std::string& text_in,
                                             const std::string& source) {
  std::vector<MetricsLine> lines;
  size_t start = 0;
  int number = 0;
  while (start < text_in.size()) {
    const size_t end = text_in.find('\n', start);
    const std::string line =
        text_in.substr(start, end == std::string::npos ? std::string::npos : end - start);
    start = end == std::string::npos ? text_in.size() : end + 1;
    ++number;
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(number);
    MetricsLine m;
    m.metrics = metrics_from_json_line(line, where);  // valid JSON, an object, every metric
    const json j = json::parse(line);
    m.episode_id = text(j, "episode_id", where);
    m.scene_id = text(j, "scene_id", where);
    const std::string target = text(j, "target_room_type", where);
    const auto type = parse_room_type(target);
    if (!type || !is_target(*type)) fail(where, "unknown target_room_type '" + target + "'");
    m.target = *type;
    lines.push_back(std::move(m));
  }
  return lines;
}

SummaryFile parse_summary_file(const std::string& text_in, const std::string& source) {
  const json j = parse_json(text_in, source);
  SummaryFile s;
  s.agent = text(j, "agent", source);
  s.nav = text(j, "nav", source);
  s.episodes = count(j, "episodes", source);
  s.success = number(j, "success", 0, 1, source);
  s.spl = number(j, "spl", 0, 1, source);
  number(j, "mean_path_length", 0, 1e6, source);
  number(j, "mean_geodesic_distance", 0, 1e6, source);
  const json& per_target = member(j, "per_target", source);
  if (!per_target.is_object()) fail(source, "field 'per_target' must be an object");
  for (const auto& [name, t] : per_target.items()) {
    const auto type = parse_room_type(name);
    const std::string where = source + ": per_target." + name;
    if (!type || !is_target(*type)) fail(where, "is not a target room type");
    count(t, "episodes", where);
    number(t, "success", 0, 1, where);
    number(t, "spl", 0, 1, where);
  }
  const json& outcomes = member(j, "outcomes", source);
  if (!outcomes.is_object()) fail(source, "field 'outcomes' must be an object");
  for (const auto& [name, n] : outcomes.items()) {
    bool known = false;
    for (int o = 0; o < kNumOutcomes; ++o) known |= name_of(static_cast<Outcome>(o)) == name;
    if (!known) fail(source + ": outcomes", "unknown outcome '" + name + "'");
    count_of(n, name, source + ": outcomes");
  }
  return s;
}

}  // namespace unscene
