#include "tests/fuzz/targets.h"

#include <functional>
#include <map>
#include <vector>

#include "agent/model_header.h"
#include "sim/episode.h"
#include "sim/error.h"
#include "sim/gzip.h"
#include "sim/house_plan.h"
#include "viewer/web/http_request.h"
#include "viewer/run/record.h"
#include "viewer/run/run_files.h"

namespace unscene::fuzz {
namespace {

using Parser = std::function<void(const std::string&, const std::string&)>;

// A model file's header as the model_header target sees it: the stored kind, a newline,
// the config text. Read as the loaders of agent/ read it.
void parse_model_header(const std::string& bytes, const std::string& source) {
  const size_t newline = bytes.find('\n');
  const std::string kind = bytes.substr(0, newline);
  const std::string config = newline == std::string::npos ? "" : bytes.substr(newline + 1);
  const nlohmann::json j = model_file::parse_header(kind, config, "", source);
  model_file::field<int>(j, "width", 24, source);
  model_file::field<int>(j, "architecture", 1, source);
  model_file::field<std::string>(j, "variant", "", source);
  model_file::field<std::vector<std::vector<double>>>(j, "val_confusion", {}, source);
}

// A request as the web viewer's reader sees it: its head parsed, the route resolved. The
// server answers a bad one with its status and one-line message, given here as an Error.
void parse_http_request(const std::string& bytes, const std::string& source) {
  HttpRequest request;
  const HeadResult head = parse_request_head(bytes, request);
  if (head.state == HeadState::bad)
    throw Error(source + ": HTTP " + std::to_string(head.error.status) + ": " + head.error.message);
  if (head.state == HeadState::incomplete) throw Error(source + ": an incomplete request head");
  try {
    route_request(request);
  } catch (const HttpError& e) {
    throw Error(source + ": HTTP " + std::to_string(e.status) + ": " + e.message);
  }
}

const std::map<std::string, Parser>& parsers() {
  static const std::map<std::string, Parser> table = {
      {"plan", [](const std::string& b, const std::string& s) { parse_house_plan(b, s); }},
      {"episodes_json",
       [](const std::string& b, const std::string& s) { episodes_from_json(b, s); }},
      {"episodes_gzip", [](const std::string& b,
                           const std::string& s) { episodes_from_json(gzip_decompress(b, s), s); }},
      {"episode_record",
       [](const std::string& b, const std::string& s) { parse_episode_file(b, s); }},
      {"steps", [](const std::string& b, const std::string& s) { parse_steps(b, s); }},
      {"metrics", [](const std::string& b, const std::string& s) { parse_metrics_lines(b, s); }},
      {"run", [](const std::string& b, const std::string& s) { parse_run_file(b, s); }},
      {"summary", [](const std::string& b, const std::string& s) { parse_summary_file(b, s); }},
      {"beliefs", [](const std::string& b, const std::string& s) { decode_beliefs(b, s); }},
      {"model_header", parse_model_header},
      {"http_request", parse_http_request},
  };
  return table;
}

}  // namespace

void parse_as(const std::string& target, const std::string& bytes, const std::string& source) {
  const auto it = parsers().find(target);
  if (it == parsers().end()) throw std::invalid_argument("no fuzz target '" + target + "'");
  it->second(bytes, source);
}

const std::vector<std::string>& targets() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& [name, parser] : parsers()) out.push_back(name);
    return out;
  }();
  return names;
}

}  // namespace unscene::fuzz
