#include "viewer/run/recorder.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "sim/episode_frame.h"
#include "sim/error.h"
#include "sim/io.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// Belief-map cells by [true class][most probable class], over the five types.
std::array<int64_t, 9> belief_confusion(
    const BeliefMaps& beliefs, const std::array<std::vector<uint8_t>, kNumTargetTypes>& truth) {
  std::array<int64_t, 9> c{};
  const int n = beliefs.size;
  for (int t = 0; t < kNumTargetTypes; ++t)
    for (int row = 0; row < n; ++row)
      for (int col = 0; col < n; ++col) {
        int best = 0;
        for (int k = 1; k < 3; ++k)
          if (beliefs.at(t, k, row, col) > beliefs.at(t, best, row, col)) best = k;
        ++c[truth[t][static_cast<size_t>(row) * n + col] * 3 + best];
      }
  return c;
}

bool holds_anything(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return false;
  if (!fs::is_directory(dir, ec)) return true;
  return fs::directory_iterator(dir, ec) != fs::directory_iterator();
}

}  // namespace

EpisodeRecorder::EpisodeRecorder(const House& house, const Env& env) : house_(house), env_(env) {
  record_.episode = env.episode();
}

void EpisodeRecorder::record(const AgentDebug& debug,
                             const std::vector<std::pair<std::string, double>>& scalars) {
  const auto& trajectory = env_.trajectory();
  const EpisodeFrame frame(record_.episode.start_pose());
  auto to_world = [&](const std::optional<Eigen::Vector2d>& p) -> std::optional<Vec3> {
    if (!p) return std::nullopt;
    return frame.to_world(*p);
  };
  for (size_t k = record_.steps.size(); k < trajectory.size(); ++k) {
    const TrajectoryStep& taken = trajectory[k];
    StepRecord step;
    step.t = taken.t;
    step.pose = taken.pose;
    step.action = taken.action;
    step.collided = taken.collided;
    step.geodesic_distance = env_.ground_truth().distance_to_target(taken.pose.position);
    step.predicted_point = to_world(debug.predicted_point);
    step.waypoint = to_world(debug.waypoint);
    // The plan, thinned to at most kMaxPlanPoints evenly spaced points (its ends kept).
    const size_t n = debug.plan.size();
    const size_t keep = std::min(n, kMaxPlanPoints);
    for (size_t j = 0; j < keep; ++j)
      step.plan.push_back(frame.to_world(debug.plan[keep == 1 ? 0 : j * (n - 1) / (keep - 1)]));
    if (const auto room = house_.scene.room_at(taken.pose.position))
      step.room_type = house_.plan().rooms[*room].type;
    if (step.predicted_point) {
      const Vec3 d = *step.predicted_point - record_.episode.goal_position();
      point_error_sum_ += std::hypot(d.x(), d.z());
      ++point_errors_;
    }
    if (debug.beliefs) {
      // The maps describe the pose the agent stood at when it made them: the one before
      // this step's action (the start for t = 0).
      const Pose& seen = trajectory[k == 0 ? 0 : k - 1].pose;
      const auto step_confusion =
          belief_confusion(*debug.beliefs, env_.ground_truth().ego_crops(seen));
      step.map_iou = confusion_miou(step_confusion);
      for (int c = 0; c < 9; ++c) confusion_[c] += step_confusion[c];
    }
    if (k + 1 == trajectory.size()) step.scalars = scalars;
    record_.steps.push_back(std::move(step));
    record_.beliefs.push_back(debug.beliefs);
    has_beliefs_ |= debug.beliefs.has_value();
  }
}

EpisodeRecord EpisodeRecorder::finish(const std::optional<std::string>& agent_error) {
  if (record_.steps.empty()) record({});
  EpisodeRecord out = record_;
  if (!has_beliefs_) out.beliefs.clear();
  out.metrics = env_.metrics();
  if (agent_error) {
    out.metrics.outcome = Outcome::agent_error;
    out.metrics.agent_error = agent_error;
  }
  if (point_errors_) out.metrics.point_error = point_error_sum_ / point_errors_;
  if (has_beliefs_) out.metrics.map_confusion = confusion_;
  return out;
}

RunRecorder::RunRecorder(RecorderOptions options) : options_(std::move(options)) {
  const fs::path& out = options_.out;
  if (out.empty()) throw Error("Recorder: no run directory given");
  if (options_.houses.empty()) throw Error(out.string() + ": Recorder: no houses directory given");
  std::error_code ec;
  if (!fs::is_directory(options_.houses, ec))
    throw Error(options_.houses.string() + ": not a directory of house plans");
  if (options_.agent.empty()) throw Error(out.string() + ": Recorder: the agent's name is empty");
  json user = json::object();
  if (!options_.config_json.empty()) {
    try {
      user = json::parse(options_.config_json);
    } catch (const json::exception&) {
      throw Error(out.string() + ": Recorder: config is not valid JSON");
    }
    if (!user.is_object()) throw Error(out.string() + ": Recorder: config must be a JSON object");
  }
  work_ = out;
  if (holds_anything(out)) {
    if (!options_.overwrite)
      throw Error(out.string() +
                  ": already holds files; pass overwrite=True to replace the run there");
    work_ = run_sibling(out, "new");
    fs::remove_all(work_, ec);
  }
  make_directories(work_ / "episodes");
  const json run = {{"format", kRunFormat},
                    {"version", kRunVersion},
                    {"command", options_.command},
                    {"config",
                     {{"houses", fs::absolute(options_.houses).string()},
                      {"houses_given", options_.houses.string()},
                      {"episodes", options_.episodes},
                      {"agent", options_.agent},
                      {"nav", options_.nav},
                      {"renderer", options_.renderer},
                      {"resolution", options_.resolution},
                      {"recorder", "unscene.Recorder"},
                      {"user", user}}},
                    {"versions", {{"unscene", "0.1.0"}, {"house_plan", kHousePlanVersion}}}};
  run_json_head_ = run.dump();
  write_run_json("running");
}

RunRecorder::~RunRecorder() {
  if (summary_) return;
  try {
    if (work_ != options_.out) {
      fs::remove_all(work_);  // the old run stays as it was
    } else {
      write_run_json("failed", "the recorder was not closed");
    }
  } catch (const std::exception&) {
    // A destructor reports nothing; run.json still says "running".
  }
}

void RunRecorder::write_run_json(const std::string& status, const std::string& error) {
  json run = json::parse(run_json_head_);
  run["status"] = status;
  if (!error.empty()) run["error"] = error;
  if (status == "complete") run["timing"] = {{"episodes_run", episodes()}};
  write_file_atomic(work_ / "run.json", run.dump(2) + "\n");
}

void RunRecorder::start_episode(const House& house, const Env& env, const std::string& renderer) {
  if (summary_) throw Error(options_.out.string() + ": the recorder is closed");
  if (open_)
    throw Error(options_.out.string() + ": episode '" + env_->episode().episode_id +
                "' is still open; end_episode() first");
  if (env.trajectory().size() != 1 || env.done())
    throw Error(options_.out.string() + ": start_episode() needs an Env just reset");
  const Episode& e = env.episode();
  for (const Episode& seen : episodes_)
    if (seen.episode_id == e.episode_id)
      throw Error(options_.out.string() + ": episode '" + e.episode_id + "' is recorded already");
  if (!fs::is_regular_file(options_.houses / (e.scene_id + ".house.json")))
    throw Error(options_.houses.string() + ": no plan of the episode's house '" + e.scene_id +
                "' (render and view read it there)");
  env_ = &env;
  renderer_ = renderer.empty() ? options_.renderer : renderer;
  open_.emplace(house, env);
}

void RunRecorder::log_step(Action action, const AgentDebug& debug,
                           const std::vector<std::pair<std::string, double>>& scalars,
                           const std::vector<std::pair<std::string, Image>>& images) {
  if (!open_) throw Error(options_.out.string() + ": log_step() without start_episode()");
  const auto& last = env_->trajectory().back();
  if (!last.action || *last.action != action)
    throw Error(options_.out.string() + ": log_step(" + std::string(name_of(action)) +
                ") after an Env step of " +
                (last.action ? std::string(name_of(*last.action)) : std::string("none")) +
                " (call it after each env.step, with that step's action)");
  if (scalars.size() > static_cast<size_t>(kMaxScalars))
    throw Error(options_.out.string() + ": at most " + std::to_string(kMaxScalars) +
                " scalars a step");
  for (const auto& [name, value] : scalars)
    if (name.empty() || name.size() > 64 || !std::isfinite(value))
      throw Error(options_.out.string() + ": scalar '" + name +
                  "' must have a name of 1 to 64 characters and a finite value");
  if (images.size() > 4) throw Error(options_.out.string() + ": at most 4 image panels a step");
  for (const auto& [name, image] : images) {
    const bool plain = !name.empty() && name.size() <= 32 &&
                       std::all_of(name.begin(), name.end(), [](unsigned char c) {
                         return std::isalnum(c) || c == '_' || c == '-';
                       });
    if (!plain)
      throw Error(options_.out.string() + ": image panel '" + name +
                  "' must be named with 1 to 32 of A-Z a-z 0-9 _ -");
    if (image.width < 1 || image.height < 1 || image.width > 2048 || image.height > 2048 ||
        image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
      throw Error(options_.out.string() + ": image panel '" + name +
                  "' must be 1 to 2048 pixels a side, RGB");
  }
  open_->record(debug, scalars);
  const std::string file = step_png(static_cast<int>(env_->trajectory().size()) - 1);
  for (const auto& [name, image] : images) {
    const fs::path dir = work_ / "episodes" / env_->episode().episode_id / "images" / name;
    make_directories(dir);
    write_file_atomic(dir / file, encode_png(image));
  }
}

EpisodeMetrics RunRecorder::end_episode(const std::optional<std::string>& agent_error) {
  if (!open_) throw Error(options_.out.string() + ": end_episode() without start_episode()");
  if (!env_->done() && !agent_error)
    throw Error(options_.out.string() + ": episode '" + env_->episode().episode_id +
                "' is not over (step until STOP or the step limit)");
  EpisodeRecord record = open_->finish(agent_error);
  open_.reset();
  record.renderer = renderer_ == "none" || renderer_.empty() ? "gl" : renderer_;
  const Episode& e = record.episode;
  const std::string line = metrics_to_json_line(e.episode_id, e.scene_id, e.target, record.metrics);
  const fs::path dir = work_ / "episodes" / e.episode_id;
  save_record(record, dir, line);
  write_file_atomic(dir / "metrics.json", line + "\n");
  episodes_.push_back(e);
  lines_.push_back(line);
  return record.metrics;
}

RunSummary RunRecorder::close() {
  if (summary_) return *summary_;
  if (open_) {
    if (env_->done()) {
      end_episode();
    } else {
      open_.reset();  // an episode that did not end is not a record
    }
  }
  RunConfig config;
  config.agent.preset = options_.agent;
  config.agent.nav = options_.nav;
  config.episodes = options_.episodes;
  config.houses = options_.houses;
  const RunSummary summary = write_run_summaries(config, work_, episodes_, lines_);
  write_run_json("complete");
  if (work_ != options_.out) replace_run_directory(work_, options_.out);
  summary_ = summary;
  return summary;
}

}  // namespace unscene
