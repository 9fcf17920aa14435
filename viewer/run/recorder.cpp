#include "viewer/run/recorder.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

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

constexpr const char* kRecordingFormat = "unscene.recording";
constexpr int kRecordingVersion = 1;
// beliefs.bin's header: the magic, the version and the step count, 4 bytes each.
constexpr size_t kBeliefHeaderBytes = 12;

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "";
  return name;
}

// A recording's head (episode.json): the episode, its renderer and its writer.
struct RecordingHead {
  Episode episode;
  std::string renderer;
  long pid = 0;
  std::string host;
};

// Whether the process `pid` of `host` is known to be gone: one of this host that is not alive
// (ours is alive). Another host's processes cannot be asked.
bool writer_gone(long pid, const std::string& host) {
  if (host != host_name() || pid == static_cast<long>(::getpid())) return false;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

RecordingHead parse_recording_head(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    const std::string what = e.what();
    throw Error(source + ": not valid JSON: " + what.substr(what.find("] ") + 2));
  }
  auto fail = [&](const std::string& problem) { throw Error(source + ": " + problem); };
  if (!j.is_object()) fail("expected a JSON object");
  if (!j.contains("format") || j["format"] != kRecordingFormat)
    fail(std::string("not an episode being recorded (format must be '") + kRecordingFormat + "')");
  if (!j.contains("version") || j["version"] != kRecordingVersion)
    fail("unsupported recording version (expected " + std::to_string(kRecordingVersion) + ")");
  RecordingHead head;
  if (!j.contains("renderer") || !j["renderer"].is_string() ||
      (j["renderer"] != "gl" && j["renderer"] != "embree"))
    fail("field 'renderer' must be gl or embree");
  head.renderer = j["renderer"].get<std::string>();
  const json writer = j.value("writer", json());
  if (!writer.is_object() || !writer.contains("pid") || !writer["pid"].is_number_integer() ||
      writer["pid"].get<long>() < 1 || !writer.contains("host") || !writer["host"].is_string())
    fail("field 'writer' must be {pid, host}");
  head.pid = writer["pid"].get<long>();
  head.host = writer["host"].get<std::string>();
  const std::vector<Episode> episodes = episodes_from_json(text, source);
  if (episodes.size() != 1) fail("expected one episode");
  head.episode = episodes[0];
  return head;
}

// The length and count of beliefs.bin's per-step chunks that lie whole at the start of
// `chunks`, at most `limit` of them. Throws Error for a chunk that no torn write explains.
std::pair<size_t, size_t> whole_belief_chunks(const std::string& chunks, size_t limit,
                                              const std::string& source) {
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= static_cast<uint32_t>(static_cast<unsigned char>(chunks[at + i])) << (8 * i);
    return v;
  };
  size_t at = 0, count = 0;
  while (count < limit && at + 4 <= chunks.size()) {
    const uint32_t size = u32(at);
    size_t end = at + 4;
    if (size != 0) {
      if (size > 1024)
        throw Error(source + ": step " + std::to_string(count) + ": belief map size out of range");
      if (end + 4 > chunks.size()) break;
      end += 4 + static_cast<size_t>(u32(end));
      if (end > chunks.size()) break;
    }
    at = end;
    ++count;
  }
  return {at, count};
}

}  // namespace

EpisodePublisher::EpisodePublisher(const fs::path& run_dir, const Episode& episode,
                                   std::string renderer, double interval_s)
    : dir_(run_dir / kRecordingDir / episode.episode_id), interval_s_(interval_s) {
  assert(interval_s >= 0);
  const json episodes = json::parse(episodes_to_json({episode}));
  const json head = {{"format", kRecordingFormat},
                     {"version", kRecordingVersion},
                     {"renderer", renderer},
                     {"writer", {{"pid", static_cast<long>(::getpid())}, {"host", host_name()}}},
                     {"episodes", episodes["episodes"]}};
  head_ = head.dump() + "\n";
}

EpisodePublisher::~EpisodePublisher() {
  if (steps_fd_ >= 0) ::close(steps_fd_);
  if (beliefs_fd_ >= 0) ::close(beliefs_fd_);
}

void EpisodePublisher::append(int fd, const std::string& bytes, const char* file) {
  // One write where the system takes it whole: a reader sees whole lines, or a torn last one.
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error((dir_ / file).string() + ": cannot write: " + std::strerror(errno));
    done += static_cast<size_t>(n);
  }
}

void EpisodePublisher::publish(const EpisodeRecord& so_far) {
  const size_t steps = so_far.steps.size();
  if (steps <= published_) return;
  const auto now = std::chrono::steady_clock::now();
  if (steps_fd_ >= 0 && now - last_ < std::chrono::duration<double>(interval_s_)) return;
  auto open_appending = [&](const char* file) {
    const int fd =
        ::open((dir_ / file).c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw Error((dir_ / file).string() + ": cannot write: " + std::strerror(errno));
    return fd;
  };
  if (steps_fd_ < 0) {
    // The head first, so that every recording names its writer; the steps follow at once.
    std::error_code ec;
    fs::remove_all(dir_, ec);                      // a dead writer's recording of this episode
    fs::create_directory(dir_.parent_path(), ec);  // shared with other episodes' publishers
    make_directories(dir_);
    write_file_atomic(dir_ / "episode.json", head_);
    steps_fd_ = open_appending("steps.jsonl");
  }
  // The maps before the steps: a reader that has read a step finds its maps.
  const auto begins = so_far.beliefs.begin();
  if (!has_beliefs_ && std::any_of(begins + published_, begins + steps,
                                   [](const auto& b) { return b.has_value(); })) {
    has_beliefs_ = true;
    beliefs_fd_ = open_appending("beliefs.part");
    beliefs_published_ = 0;  // the steps before, without maps, too
  }
  if (has_beliefs_) {
    std::string chunks;
    for (size_t k = beliefs_published_; k < steps; ++k)
      chunks += encode_beliefs({so_far.beliefs[k]}).substr(kBeliefHeaderBytes);
    append(beliefs_fd_, chunks, "beliefs.part");
    belief_chunks_ += chunks;
    beliefs_published_ = steps;
  }
  const std::vector<StepRecord> fresh(so_far.steps.begin() + published_, so_far.steps.end());
  append(steps_fd_, steps_to_jsonl(fresh), "steps.jsonl");
  published_ = steps;
  last_ = now;
}

void EpisodePublisher::save(EpisodeRecord record, const fs::path& dir,
                            const std::string& metrics_line) {
  if (!record.beliefs.empty()) {
    // beliefs.bin is its header and a chunk a step, each step's maps compressed alone.
    assert(record.beliefs.size() == record.steps.size());
    std::string bytes = encode_beliefs({});
    const size_t steps = record.beliefs.size();
    for (int i = 0; i < 4; ++i) bytes[8 + i] = static_cast<char>((steps >> (8 * i)) & 0xFF);
    bytes += belief_chunks_;
    for (size_t k = beliefs_published_; k < steps; ++k)
      bytes += encode_beliefs({record.beliefs[k]}).substr(kBeliefHeaderBytes);
    make_directories(dir);
    write_file_atomic(dir / "beliefs.bin", bytes);
    record.beliefs.clear();  // written: save_record writes the other files, episode.json last
  }
  save_record(record, dir, metrics_line);
  remove();
}

void EpisodePublisher::remove() {
  if (steps_fd_ >= 0) ::close(steps_fd_);
  if (beliefs_fd_ >= 0) ::close(beliefs_fd_);
  steps_fd_ = beliefs_fd_ = -1;
  std::error_code ec;
  fs::remove_all(dir_, ec);
  if (ec) throw Error(dir_.string() + ": cannot remove the episode's recording: " + ec.message());
}

Recording load_recording(const fs::path& dir, const RecordFileReader& read, bool maps) {
  const fs::path head_path = dir / "episode.json";
  const std::optional<std::string> head_text = read(head_path);
  if (!head_text) throw Error(head_path.string() + ": cannot read: " + std::strerror(ENOENT));
  const RecordingHead head = parse_recording_head(*head_text, head_path.string());
  Recording out;
  out.writer_pid = head.pid;
  out.writer_host = head.host;
  out.record.episode = head.episode;
  out.record.renderer = head.renderer;
  const fs::path steps_path = dir / "steps.jsonl";
  if (const std::optional<std::string> text = read(steps_path)) {
    const size_t whole = text->rfind('\n');  // a torn last line is the next read's
    if (whole != std::string::npos)
      out.record.steps = parse_steps(text->substr(0, whole + 1), steps_path.string());
  }
  const fs::path beliefs_path = dir / "beliefs.part";
  if (const std::optional<std::string> chunks = read(beliefs_path)) {
    const auto [length, count] =
        whole_belief_chunks(*chunks, out.record.steps.size(), beliefs_path.string());
    // Steps whose maps are not on disk yet wait for the next read.
    out.record.steps.resize(count);
    out.has_maps = count > 0;
    if (maps) {
      std::string bytes = encode_beliefs({});  // the header, its step count set below
      for (int i = 0; i < 4; ++i) bytes[8 + i] = static_cast<char>((count >> (8 * i)) & 0xFF);
      bytes += chunks->substr(0, length);
      out.record.beliefs = decode_beliefs(bytes, beliefs_path.string());
    }
  }
  return out;
}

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

bool recording_writer_gone(const Recording& recording) {
  return writer_gone(recording.writer_pid, recording.writer_host);
}

void remove_dead_recordings(const fs::path& run) {
  const fs::path recordings = run / kRecordingDir;
  std::error_code ec;
  std::vector<fs::path> dead;
  for (auto it = fs::directory_iterator(recordings, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    const fs::path head = it->path() / "episode.json";
    bool gone = true;  // without a readable head, no writer can be named
    try {
      if (fs::is_regular_file(head)) {
        const RecordingHead h = parse_recording_head(read_file(head), head.string());
        gone = writer_gone(h.pid, h.host);
      }
    } catch (const Error&) {
    }
    if (gone) dead.push_back(it->path());
  }
  for (const fs::path& path : dead) {
    fs::remove_all(path, ec);
    if (ec) throw Error(path.string() + ": cannot remove a dead run's recording: " + ec.message());
  }
}

RunRecorder::RunRecorder(RecorderOptions options) : options_(std::move(options)) {
  const fs::path& out = options_.out;
  if (out.empty()) throw Error("Recorder: no run directory given");
  if (options_.houses.empty()) throw Error(out.string() + ": Recorder: no houses directory given");
  std::error_code ec;
  if (!fs::is_directory(options_.houses, ec))
    throw Error(options_.houses.string() + ": not a directory of house plans");
  if (options_.agent.empty()) throw Error(out.string() + ": Recorder: the agent's name is empty");
  if (!(options_.publish_interval_s >= 0) || !std::isfinite(options_.publish_interval_s))
    throw Error(out.string() + ": Recorder: publish_interval_s must be a finite number >= 0");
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
  published_.emplace(work_, e, record_renderer(), options_.publish_interval_s);
}

std::string RunRecorder::record_renderer() const {
  return renderer_ == "none" || renderer_.empty() ? "gl" : renderer_;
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
  published_->publish(open_->so_far());  // after the images: a step published has its panels
}

EpisodeMetrics RunRecorder::end_episode(const std::optional<std::string>& agent_error) {
  if (!open_) throw Error(options_.out.string() + ": end_episode() without start_episode()");
  if (!env_->done() && !agent_error)
    throw Error(options_.out.string() + ": episode '" + env_->episode().episode_id +
                "' is not over (step until STOP or the step limit)");
  EpisodeRecord record = open_->finish(agent_error);
  open_.reset();
  record.renderer = record_renderer();
  const Episode e = record.episode;
  const EpisodeMetrics metrics = record.metrics;
  const std::string line = metrics_to_json_line(e.episode_id, e.scene_id, e.target, metrics);
  const fs::path dir = work_ / "episodes" / e.episode_id;
  published_->save(std::move(record), dir, line);
  published_.reset();
  write_file_atomic(dir / "metrics.json", line + "\n");
  episodes_.push_back(e);
  lines_.push_back(line);
  return metrics;
}

RunSummary RunRecorder::close() {
  if (summary_) return *summary_;
  if (open_) {
    if (env_->done()) {
      end_episode();
    } else {
      open_.reset();  // an episode that did not end is not a record
      published_->remove();
      published_.reset();
    }
  }
  RunConfig config;
  config.agent.preset = options_.agent;
  config.agent.nav = options_.nav;
  config.episodes = options_.episodes;
  config.houses = options_.houses;
  const RunSummary summary = write_run_summaries(config, work_, episodes_, lines_);
  std::error_code ec;
  fs::remove_all(work_ / kRecordingDir, ec);  // a complete run has no episode being recorded
  if (ec) throw Error((work_ / kRecordingDir).string() + ": cannot remove: " + ec.message());
  write_run_json("complete");
  if (work_ != options_.out) replace_run_directory(work_, options_.out);
  summary_ = summary;
  return summary;
}

}  // namespace unscene
