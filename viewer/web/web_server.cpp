#include "viewer/web/web_server.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <list>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "render/map_image.h"
#include "sim/error.h"
#include "sim/house.h"
#include "sim/io.h"
#include "viewer/run/record.h"
#include "viewer/run/recorder.h"
#include "viewer/run/run_driver.h"
#include "viewer/run/run_files.h"
#include "viewer/video/composer.h"
#include "viewer/video/map_svg.h"
#include "viewer/video/rasterizer.h"
#include "viewer/video/render_episode.h"
#include "viewer/video/video_writer.h"
#include "viewer/web/http_request.h"
#include "viewer/web/web_assets.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// Messages may quote request bytes that are not UTF-8; they are replaced, never thrown on.
std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

std::string mime_of(const std::string& name) {
  auto ends = [&](const char* suffix) {
    const size_t n = std::strlen(suffix);
    return name.size() > n && name.compare(name.size() - n, n, suffix) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  return "application/octet-stream";
}

const char* reason(int status) {
  switch (status) {
    case 200: return "OK";
    case 400: return "Bad Request";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 410: return "Gone";
    case 414: return "URI Too Long";
    case 431: return "Request Header Fields Too Large";
    case 503: return "Service Unavailable";
    case 505: return "HTTP Version Not Supported";
    default: return status >= 500 ? "Internal Server Error" : "Bad Request";
  }
}

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::string extra_headers;  // whole lines, CRLF-terminated
};

Response error_response(int status, const std::string& message) {
  Response r;
  r.status = status;
  r.body = dump(json{{"error", message}});
  if (status == 405) r.extra_headers = "Allow: GET, HEAD\r\n";
  return r;
}

// The bytes on the wire: status line, headers, and the body unless the request was HEAD.
std::string serialise(const Response& r, bool head_only, bool keep_alive) {
  std::string out = "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) + "\r\n";
  out += "Content-Type: " + r.content_type + "\r\n";
  out += "Content-Length: " + std::to_string(r.body.size()) + "\r\n";
  out += keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n";
  out += "X-Content-Type-Options: nosniff\r\nCache-Control: no-store\r\n";
  out += r.extra_headers + "\r\n";
  if (!head_only) out += r.body;
  return out;
}

bool inside(const fs::path& root, const fs::path& canonical_path) {
  const auto [end, _] =
      std::mismatch(root.begin(), root.end(), canonical_path.begin(), canonical_path.end());
  return end == root.end();
}

// Episode ids sort as numbers when they are numbers, so "10" follows "9".
bool id_before(const std::string& a, const std::string& b) {
  const bool da = !a.empty() && std::all_of(a.begin(), a.end(), ::isdigit);
  const bool db = !b.empty() && std::all_of(b.begin(), b.end(), ::isdigit);
  if (da && db && a.size() != b.size()) return a.size() < b.size();
  return a < b;
}

struct Run {
  fs::path dir;  // canonical
  std::string name;
  std::unique_ptr<HouseSet> houses;  // opened on first use
  std::mutex mutex;

  std::string where(const fs::path& path) const { return path.string(); }

  // Whether `path` exists; throws HttpError 403 when it resolves (through any symlink) to a
  // place outside the run.
  bool has(const fs::path& path) const {
    std::error_code ec;
    if (!fs::exists(path, ec)) return false;
    const fs::path real = fs::canonical(path, ec);
    if (ec) return false;
    if (!inside(dir, real)) throw HttpError{403, where(path) + ": resolves outside its run"};
    return true;
  }

  // The bytes of a regular file of the run, or nothing where there is no such file. The
  // check is made on the file opened (its /proc/self/fd link), so a symlink swapped in after
  // a check is caught too.
  std::optional<std::string> read_if_present(const fs::path& path) const {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 && (errno == ENOENT || errno == ENOTDIR)) return std::nullopt;
    if (fd < 0) throw HttpError{404, where(path) + ": " + std::strerror(errno)};
    struct Closer {
      int fd;
      ~Closer() { ::close(fd); }
    } closer{fd};
    std::error_code ec;
    const fs::path real = fs::read_symlink("/proc/self/fd/" + std::to_string(fd), ec);
    if (ec || !inside(dir, real)) throw HttpError{403, where(path) + ": resolves outside its run"};
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
      throw HttpError{403, where(path) + ": not a regular file"};
    std::string bytes(static_cast<size_t>(st.st_size), '\0');
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    bytes.resize(done);
    return bytes;
  }

  std::string read(const fs::path& path) const {
    std::optional<std::string> bytes = read_if_present(path);
    if (!bytes) throw HttpError{404, where(path) + ": " + std::strerror(ENOENT)};
    return std::move(*bytes);
  }
};

// An episode's metrics as the API serves them: the metrics line's fields.
json metrics_object(const std::string& episode_id, const std::string& scene_id, RoomType target,
                    const EpisodeMetrics& metrics) {
  return json::parse(metrics_to_json_line(episode_id, scene_id, target, metrics));
}

// Every line of a metrics file (metrics.jsonl, or an episode's metrics.json), each field
// checked, as the API serves them.
void append_metrics(const std::string& text, const std::string& source, json& out) {
  for (const MetricsLine& line : parse_metrics_lines(text, source))
    out.push_back(metrics_object(line.episode_id, line.scene_id, line.target, line.metrics));
}

// A composer for one episode at one scale, kept while it is being looked at. Its renderer
// is used by one worker at a time (the mutex) and may be destroyed by any thread.
struct Drawing {
  EpisodeRecord record;
  // An episode being recorded: its steps so far, a frame each (no final frame, which shows
  // the metrics). A saved record has a frame more than steps.
  bool recording = false;
  int frames = 0;
  std::optional<EpisodeRecord> overlay;  // another run's record of the episode (compare)
  std::optional<TopDownMaps> own_maps;   // a record's own top-down map, when it has one
  std::unique_ptr<Composer> composer;
  Rasterizer rasterizer;
  std::mutex mutex;
};

// One client connection, owned by the I/O thread.
struct Connection {
  // draining: answered and shut down for writing; what the client still sends is read and
  // dropped for a moment, so that closing does not reset the connection before the client
  // has read the answer (a lingering close).
  enum class State { reading, working, writing, draining };
  int fd = -1;
  State state = State::reading;
  std::string in;  // received, not yet parsed
  std::string out;
  size_t sent = 0;
  bool close_after = false;
  bool head_started = false;
  size_t scanned = 0;        // bytes of `in` known to hold no complete line of an unfinished head
  bool peer_closed = false;  // the client shut its side down; answer what arrived, then close
  Clock::time_point deadline;
};

struct Job {
  uint64_t connection;
  HttpRequest request;
  Route route;
};

// A queue of jobs and the threads that take them.
struct Lane {
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<Job> jobs;
  bool closed = false;
  std::vector<std::thread> threads;
};

struct Done {
  uint64_t connection;
  std::string bytes;
  bool close_after;
};

}  // namespace

struct WebServer::Impl {
  // Live sessions add their runs while workers read them: the list is guarded, each Run is
  // never moved or removed.
  std::mutex runs_mutex;
  std::vector<std::unique_ptr<Run>> runs;
  std::unique_ptr<LiveSessions> live;
  WebServerLimits limits;
  std::vector<std::string> host_names;  // besides loopback ones
  int listen_fd = -1;
  int wake_fd = -1;
  std::atomic<bool> stopping{false};
  std::atomic<uint64_t> clip_counter{0};  // names the clips being encoded apart

  std::mutex drawings_mutex;
  std::list<std::pair<std::string, std::shared_ptr<Drawing>>> drawings;  // most recent first
  std::map<std::string, int> frame_counts;  // "run/episode" -> frames, for every composer made

  // Frames take tens of milliseconds of CPU each; they have their own lane, so that JSON,
  // files and refusals never wait behind them.
  Lane quick_lane, frame_lane;

  // Encoded frames, most recent first, at most kFrameBytes in all: scrubbing back, the compare
  // page and a second viewer of the same episode do not compose a frame twice.
  std::mutex frames_mutex;
  std::list<std::pair<std::string, std::shared_ptr<const std::string>>> frames;
  size_t frame_bytes = 0;
  static constexpr size_t kFrameBytes = 64 << 20;
  std::mutex done_mutex;
  std::vector<Done> done;

  ~Impl() {
    if (listen_fd >= 0) ::close(listen_fd);
    if (wake_fd >= 0) ::close(wake_fd);
  }

  // ---- Answers (worker threads) ----

  Run& run(size_t index) {
    std::lock_guard<std::mutex> lock(runs_mutex);
    if (index >= runs.size()) throw HttpError{404, "no run " + std::to_string(index)};
    return *runs[index];
  }

  std::vector<Run*> all_runs() {
    std::lock_guard<std::mutex> lock(runs_mutex);
    std::vector<Run*> out;
    for (const auto& r : runs) out.push_back(r.get());
    return out;
  }

  // A live session's run directory, served from now on; returns its index.
  size_t add_live_run(const fs::path& dir, const fs::path& live_root) {
    auto r = std::make_unique<Run>();
    r->dir = fs::canonical(dir);
    r->name = r->dir.lexically_relative(fs::canonical(live_root).parent_path()).string();
    std::lock_guard<std::mutex> lock(runs_mutex);
    runs.push_back(std::move(r));
    return runs.size() - 1;
  }

  LiveSessions& live_sessions() {
    if (!live) throw HttpError{404, "live episodes are off; serve with `unscene view --live`"};
    return *live;
  }

  Response live_answer(const Route& route) {
    try {
      return live_answer_route(route);
    } catch (const UsageError& e) {
      throw LiveError(400, e.what());  // a preset or navigator the request named
    }
  }

  Response live_answer_route(const Route& route) {
    LiveSessions& l = live_sessions();
    Response res;
    switch (route.kind) {
      case Route::Kind::live_catalogue: res.body = l.catalogue(); break;
      case Route::Kind::live_list: res.body = l.list(); break;
      case Route::Kind::live_create:
        res.body = route.house.empty()
                       ? l.create(route.episode_id, route.agent, route.nav)
                       : l.create_at(route.house, *route.x, *route.z, *route.yaw_deg,
                                     route.target_type, route.agent, route.nav);
        break;
      case Route::Kind::live_house: res.body = l.house(route.house); break;
      case Route::Kind::live_house_map:
        res.body = l.house_map_png(route.house);
        res.content_type = "image/png";
        break;
      case Route::Kind::live_state: res.body = l.state(route.session); break;
      case Route::Kind::live_step:
        res.body = l.step(route.session, route.action, route.expect);
        break;
      case Route::Kind::live_swap:
        res.body = l.swap(route.session, route.component, route.value, route.expect);
        break;
      case Route::Kind::live_fork:
        res.body = l.fork(route.session, route.component, route.value, route.expect);
        break;
      case Route::Kind::live_episode:
        res.body = l.next_episode(route.session, route.episode_id);
        break;
      case Route::Kind::live_close: res.body = l.close(route.session); break;
      case Route::Kind::live_frame:
        res.body = l.frame_png(route.session, route.live_frame);
        res.content_type = "image/png";
        break;
      default: throw HttpError{404, "not found"};
    }
    return res;
  }

  RunFile run_info(const Run& r) {
    const fs::path path = r.dir / "run.json";
    return parse_run_file(r.read(path), r.where(path));
  }

  // The episode's directory after checking it and every record file in it resolve inside
  // the run.
  fs::path episode_dir(Run& r, const std::string& id) {
    const fs::path dir = r.dir / "episodes" / id;
    std::error_code ec;
    if (!r.has(r.dir / "episodes") || !r.has(dir) || !fs::is_directory(dir, ec) ||
        !r.has(dir / "episode.json"))
      throw HttpError{404, "no episode " + id};
    for (const char* file : {"steps.jsonl", "beliefs.bin", "metrics.json", "video.mp4"})
      r.has(dir / file);
    return dir;
  }

  // Where an episode is read: its saved record, or else its recording while it is being
  // recorded (recorder.h). Either directory and the files read in it must resolve inside the
  // run; 404 when there is neither.
  struct EpisodeSource {
    fs::path dir;
    bool recording = false;
  };
  EpisodeSource episode_source(Run& r, const std::string& id) {
    const fs::path saved = r.dir / "episodes" / id;
    std::error_code ec;
    if (r.has(r.dir / "episodes") && r.has(saved) && fs::is_directory(saved, ec) &&
        r.has(saved / "episode.json"))
      return {episode_dir(r, id), false};
    const fs::path recording = r.dir / kRecordingDir / id;
    if (r.has(r.dir / kRecordingDir) && r.has(recording) && fs::is_directory(recording, ec) &&
        r.has(recording / "episode.json")) {
      for (const char* file : {"steps.jsonl", "beliefs.part"}) r.has(recording / file);
      return {recording, true};
    }
    throw HttpError{404, "no episode " + id};
  }

  // An episode's recording with at least one step (with their maps where `maps`), every file
  // read through the run's checked reader; 404 before its first step.
  static Recording load_recording(const Run& r, const fs::path& dir, const std::string& id,
                                  bool maps) {
    Recording recording = unscene::load_recording(
        dir, [&r](const fs::path& path) { return r.read_if_present(path); }, maps);
    if (recording.record.steps.empty())
      throw HttpError{404, "episode " + id + " is being recorded and has no step yet"};
    return recording;
  }

  // A recording is being written while its run is running and its writer may be alive;
  // otherwise it is what an interrupted run left (a killed or failed run keeps its last
  // episodes' steps until --resume).
  static const char* recording_state(bool run_running, const Recording& recording) {
    return run_running && !recording_writer_gone(recording) ? "recording" : "interrupted";
  }
  bool is_running(Run& r) {
    try {
      return run_info(r).status == "running";
    } catch (const Error&) {
      return false;
    }
  }

  // The episodes being recorded, in episode order: id, house, target, the latest step `t`
  // and the state (recording or interrupted); one that cannot be read is listed with its
  // error. An episode whose record is saved is not listed, nor one without a step yet.
  json recordings(Run& r, bool run_running) {
    json out = json::array();
    const fs::path root = r.dir / kRecordingDir;
    std::error_code ec;
    if (!r.has(root) || !fs::is_directory(root, ec)) return out;
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(root, ec)) {
      const std::string id = entry.path().filename().string();
      if (is_episode_id(id) && !entry.is_symlink(ec) && entry.is_directory(ec)) ids.push_back(id);
    }
    std::sort(ids.begin(), ids.end(), id_before);
    for (const std::string& id : ids) {
      try {
        if (r.has(r.dir / "episodes" / id / "episode.json")) continue;  // saved meanwhile
        if (!r.has(root / id / "episode.json")) continue;
        const Recording recording = load_recording(r, root / id, id, false);
        const Episode& e = recording.record.episode;
        out.push_back({{"episode_id", id},
                       {"scene_id", e.scene_id},
                       {"target_room_type", std::string(name_of(e.target))},
                       {"t", recording.record.steps.size() - 1},
                       {"state", recording_state(run_running, recording)}});
      } catch (const HttpError& e) {
        if (e.status == 404) continue;  // no step yet
        out.push_back({{"episode_id", id}, {"state", "unreadable"}, {"error", e.message}});
      } catch (const Error& e) {
        out.push_back({{"episode_id", id}, {"state", "unreadable"}, {"error", e.what()}});
      }
    }
    return out;
  }

  // Every finished episode's metrics line: metrics.jsonl for a finished run, else the
  // per-episode completion marks, each written atomically, so a live run reads consistently.
  json episodes(Run& r) {
    json out = json::array();
    bool complete = false;
    try {
      complete = run_info(r).status == "complete";
    } catch (const Error&) {
    }
    const fs::path all = r.dir / "metrics.jsonl";
    if (complete)
      if (const auto text = r.read_if_present(all)) {
        append_metrics(*text, r.where(all), out);
        return out;
      }
    std::vector<std::string> ids;
    std::error_code ec;
    if (r.has(r.dir / "episodes") && fs::is_directory(r.dir / "episodes", ec))
      for (const auto& entry : fs::directory_iterator(r.dir / "episodes", ec)) {
        const std::string id = entry.path().filename().string();
        if (!is_episode_id(id) || entry.is_symlink(ec)) continue;  // nothing from outside the run
        if (r.has(entry.path() / "metrics.json")) ids.push_back(id);
      }
    std::sort(ids.begin(), ids.end(), id_before);
    for (const std::string& id : ids) {
      const fs::path path = r.dir / "episodes" / id / "metrics.json";
      append_metrics(r.read(path), r.where(path), out);
    }
    return out;
  }

  const House& house(Run& r, const std::string& scene) {
    std::lock_guard<std::mutex> lock(r.mutex);
    if (!r.houses) {
      run_info(r);  // run.json, which names the houses, must itself lie inside the run
      r.houses = std::make_unique<HouseSet>(run_houses_dir(r.dir));
    }
    return r.houses->get(scene);
  }

  // `layout` is a canonical spec (Route::layout).
  std::shared_ptr<Drawing> drawing(Run& r, size_t run_index, const std::string& id, int scale,
                                   bool planner, const std::string& layout = "default",
                                   std::optional<size_t> with = std::nullopt) {
    std::string key = std::to_string(run_index) + "/" + id + "/" + std::to_string(scale) +
                      (planner ? "" : "/no-planner") +
                      (layout == "default" ? "" : "/layout-" + layout) +
                      (with ? "/with-" + std::to_string(*with) : "");
    auto find = [&]() -> std::shared_ptr<Drawing> {
      for (auto it = drawings.begin(); it != drawings.end(); ++it)
        if (it->first == key) {
          drawings.splice(drawings.begin(), drawings, it);
          return it->second;
        }
      return nullptr;
    };
    {
      std::lock_guard<std::mutex> lock(drawings_mutex);
      if (auto d = find()) return d;  // only saved records are kept under their plain key
    }
    auto d = std::make_shared<Drawing>();
    const EpisodeSource source = episode_source(r, id);
    const fs::path& dir = source.dir;
    if (source.recording) {
      // A composer per count of steps so far, since the record grows between requests; the
      // count is read without the maps, which only a new composer needs.
      const std::string base = key;
      for (const bool maps : {false, true}) {
        d->record = load_recording(r, dir, id, maps).record;
        key = base + "/recording-" + std::to_string(d->record.steps.size());
        std::lock_guard<std::mutex> lock(drawings_mutex);
        if (auto made = find()) return made;
      }
      d->recording = true;
    } else {
      d->record = load_record(r, dir);
    }
    ComposerSettings settings;
    settings.scale = scale;
    settings.planner = planner;
    settings.layout = parse_frame_layout(layout);
    // The occupancy panel replays the run's depth planner, where it had one.
    if (settings.layout.has(Panel::occupancy)) settings.planner_run = planner_of(r);
    if (with) {
      Run& other = run(*with);
      d->overlay = load_record(other, episode_dir(other, id));
      const Episode &a = d->record.episode, &b = d->overlay->episode;
      if (a.scene_id != b.scene_id || a.target != b.target ||
          (a.start_position - b.start_position).norm() > 1e-3 ||
          std::abs(a.start_yaw - b.start_yaw) > 1e-3)
        throw HttpError{409, r.name + " and " + other.name + " do not hold the same episode " + id +
                                 " (house, start or target differ)"};
      settings.overlay = &*d->overlay;
    }
    if (d->record.topdown) {
      // Every file through the run's checked reader: nothing outside the run is read.
      const auto read = [&r](const fs::path& path) { return r.read_if_present(path); };
      d->own_maps = load_recorded_topdown(dir, *d->record.topdown, read);
      d->composer = std::make_unique<Composer>(nullptr, *d->own_maps, d->record, settings,
                                               recorded_views(dir, read));
    } else {
      d->composer =
          std::make_unique<Composer>(house(r, d->record.episode.scene_id), d->record, settings);
    }
    d->frames = d->composer->frame_count() - (d->recording ? 1 : 0);
    std::shared_ptr<Drawing> evicted;  // destroyed after the lock is released
    std::lock_guard<std::mutex> lock(drawings_mutex);
    if (auto other = find()) return other;  // another worker made it meanwhile
    drawings.emplace_front(key, d);
    if (!d->recording) frame_counts[std::to_string(run_index) + "/" + id] = d->frames;
    if (drawings.size() > static_cast<size_t>(limits.composers)) {
      evicted = std::move(drawings.back().second);
      drawings.pop_back();
    }
    return d;
  }

  // A record whose every file is read through the run's checked reader.
  static EpisodeRecord load_record(const Run& r, const fs::path& dir) {
    return unscene::load_record(dir,
                                [&r](const fs::path& path) { return r.read_if_present(path); });
  }

  // The agent's own image panels of an episode: the directories of images/ (docs/formats.md).
  json panels(Run& r, const fs::path& dir) {
    json out = json::array();
    std::error_code ec;
    if (!r.has(dir / "images") || !fs::is_directory(dir / "images", ec)) return out;
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir / "images", ec)) {
      const std::string name = entry.path().filename().string();
      if (is_panel_name(name) && !entry.is_symlink(ec) && entry.is_directory(ec))
        names.push_back(name);
    }
    std::sort(names.begin(), names.end());
    for (const std::string& name : names) out.push_back(name);
    return out;
  }

  // The run's depth planner, whose grid the occupancy panel replays; none for other
  // navigators. Throws Error naming run.json for a bad binding.
  std::optional<PlannerRun> planner_of(Run& r) {
    return planner_run_of(run_info(r), r.where(r.dir / "run.json"));
  }
  bool replays_planner(Run& r) {
    try {
      return planner_of(r).has_value();
    } catch (const Error&) {
      return false;  // the frame itself reports what is wrong with run.json
    }
  }

  json episode_detail(Run& r, const std::string& id) {
    const EpisodeSource source = episode_source(r, id);
    EpisodeRecord record;
    json recording = nullptr;
    bool has_maps = false;
    if (source.recording) {
      Recording being_recorded = load_recording(r, source.dir, id, false);
      record = std::move(being_recorded.record);
      has_maps = being_recorded.has_maps;
      recording = {{"state", recording_state(is_running(r), being_recorded)},
                   {"t", record.steps.size() - 1}};
    } else {
      record = load_record(r, source.dir);
      has_maps = !record.beliefs.empty();
    }
    const fs::path dir = r.dir / "episodes" / id;  // the agent's image panels are there
    json steps = json::array();
    for (const StepRecord& s : record.steps) {
      json point_error = nullptr;
      if (s.predicted_point) {
        const Vec3 d = *s.predicted_point - record.episode.goal_position();
        point_error = std::hypot(d.x(), d.z());
      }
      json scalars = json::object();
      for (const auto& [name, value] : s.scalars) scalars[name] = value;
      steps.push_back(
          {{"t", s.t},
           {"position", {s.pose.position.x(), s.pose.position.y(), s.pose.position.z()}},
           {"yaw_deg", s.pose.yaw * 180 / M_PI},
           {"action", s.action ? json(std::string(name_of(*s.action))) : json(nullptr)},
           {"collided", s.collided},
           {"geodesic_distance",
            std::isfinite(s.geodesic_distance) ? json(s.geodesic_distance) : json(nullptr)},
           {"point_error", point_error},
           {"room_type", s.room_type ? json(std::string(name_of(*s.room_type))) : json(nullptr)},
           {"map_iou", s.map_iou ? json(*s.map_iou) : json(nullptr)},
           {"scalars", scalars}});
    }
    const json metrics = source.recording
                             ? json(nullptr)
                             : metrics_object(record.episode.episode_id, record.episode.scene_id,
                                              record.episode.target, record.metrics);
    return {{"episode_id", record.episode.episode_id},
            {"scene_id", record.episode.scene_id},
            {"target_room_type", std::string(name_of(record.episode.target))},
            {"geodesic_distance", record.episode.geodesic_distance},
            {"in_progress", source.recording},
            {"recording", recording},
            {"metrics", metrics},
            {"frames", record.steps.size() + (source.recording ? 0 : 1)},
            {"has_video", !source.recording && r.has(dir / "video.mp4")},
            {"has_beliefs", has_maps},
            {"panels", panels(r, dir)},
            {"has_planner",
             std::any_of(record.steps.begin(), record.steps.end(),
                         [](const StepRecord& s) { return !s.plan.empty() || s.waypoint; })},
            {"has_occupancy", !record.topdown && replays_planner(r)},
            {"steps", steps}};
  }

  Response answer_route(const Route& route) {
    Response res;
    switch (route.kind) {
      case Route::Kind::asset: {
        const auto& assets = web_assets();
        const auto it = assets.find(route.asset);
        if (it == assets.end()) throw HttpError{404, "not found"};
        res.body = std::string(it->second);
        res.content_type = mime_of(route.asset);
        return res;
      }
      case Route::Kind::runs: {
        json out = json::array();
        const std::vector<Run*> served = all_runs();
        // The runs of open live sessions say so: the episode being played, at its step.
        const json sessions = live ? json::parse(live->list()) : json::array();
        for (size_t i = 0; i < served.size(); ++i) {
          Run& r = *served[i];
          json summary = nullptr;
          const fs::path summary_path = r.dir / "summary.json";
          if (const auto text = r.read_if_present(summary_path)) {
            parse_summary_file(*text, r.where(summary_path));  // every field checked
            summary = json::parse(*text);
          }
          const RunFile info = run_info(r);
          out.push_back(
              {{"index", i},
               {"name", r.name},
               {"status", info.status},
               {"agent", info.agent.value_or("")},
               {"episodes_done", episodes(r).size()},
               {"episodes_total", info.episodes_total ? json(*info.episodes_total) : json(nullptr)},
               {"summary", summary},
               {"recording", recordings(r, info.status == "running")},
               {"live", nullptr}});
          for (const json& s : sessions)
            if (s["run"] == i)
              out.back()["live"] = {
                  {"session", s["session"]}, {"episode_id", s["episode_id"]}, {"t", s["t"]}};
        }
        res.body = dump(out);
        return res;
      }
      case Route::Kind::episodes: {
        json kept = json::array();
        for (const json& e : episodes(run(route.run))) {
          if (route.success && e.value("success", false) != *route.success) continue;
          if (route.target && e.value("target_room_type", "") != *route.target) continue;
          if (route.outcome && e.value("outcome", "") != *route.outcome) continue;
          if (route.scene && e.value("scene_id", "") != *route.scene) continue;
          kept.push_back(e);
        }
        res.body = dump(kept);
        return res;
      }
      case Route::Kind::episode:
        res.body = dump(episode_detail(run(route.run), route.episode_id));
        return res;
      case Route::Kind::frame: {
        Run& r = run(route.run);
        const std::string key = frame_key(route);
        res.content_type = "image/png";
        if (auto png = cached_frame(key)) {
          res.body = *png;
          return res;
        }
        if (const int count = known_frame_count(route); count >= 0 && route.frame >= count)
          throw HttpError{404, "no frame " + std::to_string(route.frame)};
        auto d = drawing(r, route.run, route.episode_id, route.scale, route.planner, route.layout,
                         route.with);
        // A recording's frames are kept apart by its count of steps so far: they change as it
        // grows (the path's colour ramp spans the steps so far).
        const std::string kept =
            d->recording ? key + "/recording-" + std::to_string(d->record.steps.size()) : key;
        if (d->recording)
          if (auto png = cached_frame(kept)) {
            res.body = *png;
            return res;
          }
        {
          std::lock_guard<std::mutex> lock(d->mutex);
          if (route.frame >= d->frames)
            throw HttpError{404, "no frame " + std::to_string(route.frame) +
                                     (d->recording ? " (the episode's recording has " +
                                                         std::to_string(d->frames) + " so far)"
                                                   : "")};
          res.body = encode_png(d->rasterizer.draw(d->composer->describe(route.frame)));
        }
        cache_frame(kept, res.body);
        return res;
      }
      case Route::Kind::map_svg: {
        // The allocentric map of the frame, drawn from the default layout's description.
        Run& r = run(route.run);
        auto d = drawing(r, route.run, route.episode_id, route.scale, route.planner, "default",
                         route.with);
        {
          std::lock_guard<std::mutex> lock(d->mutex);
          if (route.frame >= d->frames)
            throw HttpError{404, "no frame " + std::to_string(route.frame)};
          const FrameDescription f = d->composer->describe(route.frame);
          // The rooms as polygons rather than the map's cells.
          const MapCells cells = d->composer->map_cells(route.frame);
          res.body = panel_svg(f, d->composer->map_panel(),
                               "episode " + route.episode_id + ", " + r.name + ", frame " +
                                   std::to_string(route.frame) + ": the allocentric map",
                               &cells);
        }
        res.content_type = "image/svg+xml";
        res.extra_headers = "Content-Disposition: attachment; filename=\"episode-" +
                            route.episode_id + "-frame-" + std::to_string(route.frame) +
                            "-map.svg\"\r\n";
        return res;
      }
      case Route::Kind::panel: {
        Run& r = run(route.run);
        episode_source(r, route.episode_id);  // saved or being recorded, inside the run
        const fs::path path =
            r.dir / "episodes" / route.episode_id / "images" / route.panel / step_png(route.frame);
        const auto bytes = r.read_if_present(path);
        if (!bytes)
          throw HttpError{404,
                          "no panel " + route.panel + " at step " + std::to_string(route.frame)};
        res.body = *bytes;
        res.content_type = "image/png";
        return res;
      }
      case Route::Kind::clip: {
        // Encoded on demand into a temporary file, which is read back and removed.
        Run& r = run(route.run);
        auto d = drawing(r, route.run, route.episode_id, route.scale, route.planner, route.layout);
        const fs::path temporary =
            fs::temp_directory_path() / ("unscene-clip-" + std::to_string(::getpid()) + "-" +
                                         std::to_string(clip_counter.fetch_add(1)) + ".mp4");
        struct Remover {
          fs::path path;
          ~Remover() {
            std::error_code ec;
            fs::remove(path, ec);
          }
        } remover{temporary};
        {
          std::lock_guard<std::mutex> lock(d->mutex);
          if (route.to >= d->frames)
            throw HttpError{404, "no frame " + std::to_string(route.to) + " (the episode has " +
                                     std::to_string(d->frames) + ")"};
          VideoWriter video(temporary, d->composer->width(), d->composer->height());
          for (int t = route.from; t <= route.to; ++t)
            video.write(d->rasterizer.draw(d->composer->describe(t)));
          video.close();
        }
        res.body = read_file(temporary);
        res.content_type = "video/mp4";
        res.extra_headers = "Content-Disposition: attachment; filename=\"episode-" +
                            route.episode_id + "-" + std::to_string(route.from) + "-" +
                            std::to_string(route.to) + ".mp4\"\r\n";
        return res;
      }
      case Route::Kind::video: {
        Run& r = run(route.run);
        const fs::path path = episode_dir(r, route.episode_id) / "video.mp4";
        if (!r.has(path)) throw HttpError{404, "no video for this episode"};
        res.body = r.read(path);
        res.content_type = "video/mp4";
        res.extra_headers = "Content-Disposition: attachment; filename=\"video.mp4\"\r\n";
        return res;
      }
      case Route::Kind::live_catalogue:
      case Route::Kind::live_list:
      case Route::Kind::live_create:
      case Route::Kind::live_state:
      case Route::Kind::live_step:
      case Route::Kind::live_swap:
      case Route::Kind::live_fork:
      case Route::Kind::live_episode:
      case Route::Kind::live_close:
      case Route::Kind::live_frame:
      case Route::Kind::live_house:
      case Route::Kind::live_house_map: return live_answer(route);
    }
    throw HttpError{404, "not found"};
  }

  static std::string frame_key(const Route& route) {
    return std::to_string(route.run) + "/" + route.episode_id + "/" + std::to_string(route.scale) +
           "/" + std::to_string(route.frame) + (route.planner ? "" : "/no-planner") +
           (route.layout == "default" ? "" : "/layout-" + route.layout) +
           (route.with ? "/with-" + std::to_string(*route.with) : "");
  }

  // The episode's frame count once a composer has been made for it, else -1.
  int known_frame_count(const Route& route) {
    std::lock_guard<std::mutex> lock(drawings_mutex);
    const auto it = frame_counts.find(std::to_string(route.run) + "/" + route.episode_id);
    return it == frame_counts.end() ? -1 : it->second;
  }

  // Whether a frame request needs no composing: cached, or past the episode's known end.
  bool frame_is_quick(const Route& route) {
    const int count = known_frame_count(route);
    if (count >= 0 && route.frame >= count) return true;
    const std::string key = frame_key(route);
    std::lock_guard<std::mutex> lock(frames_mutex);
    return std::any_of(frames.begin(), frames.end(), [&](const auto& e) { return e.first == key; });
  }

  std::shared_ptr<const std::string> cached_frame(const std::string& key) {
    std::lock_guard<std::mutex> lock(frames_mutex);
    for (auto it = frames.begin(); it != frames.end(); ++it)
      if (it->first == key) {
        frames.splice(frames.begin(), frames, it);
        return it->second;
      }
    return nullptr;
  }

  void cache_frame(const std::string& key, const std::string& png) {
    if (png.size() > kFrameBytes / 8) return;
    auto bytes = std::make_shared<const std::string>(png);
    std::lock_guard<std::mutex> lock(frames_mutex);
    for (const auto& entry : frames)
      if (entry.first == key) return;
    frames.emplace_front(key, std::move(bytes));
    frame_bytes += png.size();
    while (frame_bytes > kFrameBytes) {
      frame_bytes -= frames.back().second->size();
      frames.pop_back();
    }
  }

  Response answer(const Route& route) {
    try {
      return answer_route(route);
    } catch (const HttpError& e) {
      return error_response(e.status, e.message);
    } catch (const LiveError& e) {
      return error_response(e.status(), e.what());
    } catch (const Error& e) {
      return error_response(500, e.what());
    } catch (const std::exception& e) {
      return error_response(500, e.what());
    }
  }

  void work(Lane& lane) {
    while (true) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(lane.mutex);
        lane.ready.wait(lock, [&] { return lane.closed || !lane.jobs.empty(); });
        if (lane.jobs.empty()) return;
        job = std::move(lane.jobs.front());
        lane.jobs.pop_front();
      }
      const bool keep_alive = job.request.keep_alive;
      std::string bytes = serialise(answer(job.route), job.request.method == "HEAD", keep_alive);
      {
        std::lock_guard<std::mutex> lock(done_mutex);
        done.push_back({job.connection, std::move(bytes), !keep_alive});
      }
      wake();
    }
  }

  void wake() {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd, &one, sizeof one);
  }

  // ---- Sockets (the I/O thread) ----

  std::unordered_map<uint64_t, Connection> connections;
  uint64_t next_id = 1;

  void respond_now(Connection& c, const Response& r, bool close_after, bool head_only = false) {
    c.out = serialise(r, head_only, !close_after);
    c.sent = 0;
    c.close_after = close_after;
    c.state = Connection::State::writing;
    c.deadline = Clock::now() + seconds(limits.write_timeout_s);
  }

  static Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  }

  // Parses what has arrived: a complete head becomes a job, a bad one an error answer.
  void try_parse(uint64_t id, Connection& c) {
    if (c.state != Connection::State::reading || c.in.empty()) return;
    auto wait_for_more = [&] {
      if (!c.head_started) {
        c.head_started = true;
        c.deadline = Clock::now() + seconds(limits.head_timeout_s);
      }
    };
    // A head trickling in is parsed again only when a line has ended, not at every byte.
    if (c.in.find('\n', c.scanned) == std::string::npos && c.in.size() <= kMaxRequestHead) {
      c.scanned = c.in.size();
      wait_for_more();
      return;
    }
    HttpRequest request;
    const HeadResult head = parse_request_head(c.in, request);
    c.scanned = c.in.size();
    if (head.state == HeadState::incomplete) {
      wait_for_more();
      return;
    }
    if (head.state == HeadState::bad) {
      respond_now(c, error_response(head.error.status, head.error.message), true);
      return;
    }
    c.in.erase(0, head.length);
    c.head_started = false;
    c.scanned = 0;
    const std::string* host = request.header("host");
    if (!host_allowed(*host, host_names)) {
      respond_now(c,
                  error_response(403, "Host '" + host->substr(0, 64) +
                                          "' is not this server (DNS rebinding?); see --host"),
                  true, request.method == "HEAD");
      return;
    }
    Route route;
    try {
      route = route_request(request);
    } catch (const HttpError& e) {
      respond_now(c, error_response(e.status, e.message), !request.keep_alive,
                  request.method == "HEAD");
      return;
    }
    c.state = Connection::State::working;
    // Live steps, swaps and new sessions run an agent and a renderer: frame work too.
    const bool composes =
        (route.kind == Route::Kind::frame && !frame_is_quick(route)) ||
        route.kind == Route::Kind::clip || route.kind == Route::Kind::map_svg ||
        route.kind == Route::Kind::live_create || route.kind == Route::Kind::live_step ||
        route.kind == Route::Kind::live_swap || route.kind == Route::Kind::live_fork ||
        route.kind == Route::Kind::live_episode || route.kind == Route::Kind::live_frame ||
        route.kind == Route::Kind::live_house ||  // builds the house on first use
        route.kind == Route::Kind::live_house_map;
    Lane& lane = composes ? frame_lane : quick_lane;
    {
      std::lock_guard<std::mutex> lock(lane.mutex);
      lane.jobs.push_back({id, std::move(request), std::move(route)});
    }
    lane.ready.notify_one();
  }

  // Reads what the socket holds; false when the connection is to be closed.
  bool receive(Connection& c) {
    char buffer[16384];
    while (true) {
      const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, 0);
      if (n > 0) {
        // Bytes after a request being answered wait (pipelining) up to one more head.
        if (c.in.size() + static_cast<size_t>(n) > 2 * kMaxRequestHead) return false;
        c.in.append(buffer, static_cast<size_t>(n));
        if (c.state == Connection::State::reading && c.in.size() > kMaxRequestHead) break;
        continue;
      }
      if (n == 0) {
        c.peer_closed = true;
        return !c.in.empty();
      }
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    return true;
  }

  // Writes what the socket takes; false when the connection is to be closed.
  bool transmit(uint64_t id, Connection& c) {
    while (c.sent < c.out.size()) {
      const ssize_t n = ::send(c.fd, c.out.data() + c.sent, c.out.size() - c.sent, MSG_NOSIGNAL);
      if (n > 0) {
        c.sent += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK);
    }
    if (c.close_after) {
      ::shutdown(c.fd, SHUT_WR);
      c.state = Connection::State::draining;
      c.deadline = Clock::now() + std::chrono::seconds(2);
      c.out.clear();
      c.in.clear();
      return true;
    }
    c.out.clear();
    c.out.shrink_to_fit();
    c.sent = 0;
    c.state = Connection::State::reading;
    c.deadline = Clock::now() + seconds(limits.idle_timeout_s);
    try_parse(id, c);
    return true;
  }

  void close_connection(uint64_t id) {
    const auto it = connections.find(id);
    if (it == connections.end()) return;
    ::close(it->second.fd);
    connections.erase(it);
  }

  void accept_all() {
    while (true) {
      const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EINTR) continue;
        return;  // EAGAIN, or a transient error (EMFILE, ECONNABORTED): try again later
      }
      if (static_cast<int>(connections.size()) >= limits.max_connections) {
        const std::string busy =
            serialise(error_response(503, "too many connections; try again shortly"), false, false);
        [[maybe_unused]] const ssize_t n = ::send(fd, busy.data(), busy.size(), MSG_NOSIGNAL);
        ::close(fd);
        continue;
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      Connection c;
      c.fd = fd;
      c.deadline = Clock::now() + seconds(limits.idle_timeout_s);
      connections.emplace(next_id++, std::move(c));
    }
  }

  void collect_done() {
    std::vector<Done> finished;
    {
      std::lock_guard<std::mutex> lock(done_mutex);
      finished.swap(done);
    }
    for (Done& d : finished) {
      const auto it = connections.find(d.connection);
      if (it == connections.end()) continue;
      Connection& c = it->second;
      c.out = std::move(d.bytes);
      c.sent = 0;
      c.close_after = d.close_after || c.peer_closed;
      c.state = Connection::State::writing;
      c.deadline = Clock::now() + seconds(limits.write_timeout_s);
      if (!transmit(d.connection, c)) close_connection(d.connection);
    }
  }

  void loop() {
    std::vector<pollfd> fds;
    std::vector<uint64_t> ids;
    while (!stopping.load()) {
      fds.clear();
      ids.clear();
      fds.push_back({wake_fd, POLLIN, 0});
      fds.push_back({listen_fd, POLLIN, 0});
      Clock::time_point next = Clock::now() + std::chrono::seconds(1);
      for (auto& [id, c] : connections) {
        if (c.state == Connection::State::working) continue;
        const bool reads =
            c.state == Connection::State::reading || c.state == Connection::State::draining;
        fds.push_back({c.fd, static_cast<short>(reads ? POLLIN : POLLOUT), 0});
        ids.push_back(id);
        next = std::min(next, c.deadline);
      }
      const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - Clock::now());
      const int ready =
          ::poll(fds.data(), fds.size(), static_cast<int>(std::max<long>(0, wait.count()) + 1));
      if (ready < 0 && errno != EINTR) throw Error(std::string("poll: ") + std::strerror(errno));
      if (stopping.load()) break;
      if (fds[0].revents & POLLIN) {
        uint64_t count;
        [[maybe_unused]] const ssize_t n = ::read(wake_fd, &count, sizeof count);
      }
      collect_done();
      for (size_t k = 2; k < fds.size(); ++k) {
        if (!fds[k].revents) continue;
        const auto it = connections.find(ids[k - 2]);
        if (it == connections.end()) continue;
        Connection& c = it->second;
        bool keep = true;
        if (c.state == Connection::State::reading) {
          keep = receive(c);
          if (keep) try_parse(it->first, c);
          if (keep && c.peer_closed && c.state == Connection::State::reading) keep = false;
          if (keep && c.state == Connection::State::writing) keep = transmit(it->first, c);
        } else if (c.state == Connection::State::writing) {
          keep = (fds[k].revents & (POLLERR | POLLHUP)) ? false : transmit(it->first, c);
        } else if (c.state == Connection::State::draining) {
          char sink[16384];
          ssize_t n;
          while ((n = ::recv(c.fd, sink, sizeof sink, 0)) > 0) {
          }
          keep = n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR);
        }
        if (!keep) close_connection(it->first);
      }
      if (fds[1].revents & POLLIN) accept_all();
      // Past their deadline: a head that did not arrive, an idle connection, an answer not read.
      const Clock::time_point now = Clock::now();
      std::vector<uint64_t> expired;
      for (auto& [id, c] : connections)
        if (c.state != Connection::State::working && now >= c.deadline) expired.push_back(id);
      for (uint64_t id : expired) {
        Connection& c = connections.at(id);
        if (c.state == Connection::State::reading && c.head_started) {
          const std::string late = serialise(
              error_response(408, "the request head did not arrive in time"), false, false);
          [[maybe_unused]] const ssize_t n = ::send(c.fd, late.data(), late.size(), MSG_NOSIGNAL);
        }
        close_connection(id);
      }
    }
  }
};

WebServer::WebServer(std::vector<fs::path> runs, WebServerLimits limits,
                     std::optional<LiveOptions> live)
    : impl_(new Impl) {
  if (runs.empty() && !live) throw UsageError("give at least one run directory");
  if (limits.frame_workers == 0)
    limits.frame_workers = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 2, 8);
  if (limits.workers < 1 || limits.frame_workers < 1 || limits.max_connections < 1 ||
      limits.composers < 1)
    throw UsageError("the web server needs at least one worker and one connection");
  impl_->limits = limits;
  for (const fs::path& dir : runs) {
    std::error_code ec;
    if (!fs::exists(dir / "run.json", ec))
      throw Error(dir.string() + ": not a run directory (no run.json)");
    auto r = std::make_unique<Run>();
    r->dir = fs::canonical(dir);
    impl_->runs.push_back(std::move(r));
  }
  // Each run is named by its path below the directory that holds them all, so that two
  // runs/random of different experiments never look alike.
  fs::path root = runs.empty() ? fs::path() : impl_->runs.front()->dir.parent_path();
  for (const auto& r : impl_->runs)
    while (!root.empty() && root != root.root_path() &&
           std::mismatch(root.begin(), root.end(), r->dir.begin(), r->dir.end()).first !=
               root.end())
      root = root.parent_path();
  for (const auto& r : impl_->runs) {
    r->name = r->dir.lexically_relative(root).string();
    if (r->name.empty() || r->name == ".") r->name = r->dir.filename().string();
  }
  impl_->wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (impl_->wake_fd < 0) throw Error(std::string("eventfd: ") + std::strerror(errno));
  if (live) {
    const fs::path live_root = live->out;
    impl_->live = std::make_unique<LiveSessions>(std::move(*live));
    Impl* m = impl_.get();
    impl_->live->on_new_run = [m, live_root](const fs::path& dir) -> std::optional<size_t> {
      return m->add_live_run(dir, live_root);
    };
  }
}

WebServer::~WebServer() = default;

int WebServer::bind(const std::string& host, int port) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const int status = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (status != 0) throw Error("cannot listen on " + where + ": " + ::gai_strerror(status));
  std::unique_ptr<addrinfo, decltype(&::freeaddrinfo)> addresses(found, ::freeaddrinfo);
  const int fd = ::socket(found->ai_family, found->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC,
                          found->ai_protocol);
  if (fd < 0) throw Error("cannot listen on " + where + ": " + std::strerror(errno));
  // SO_REUSEADDR only (a restart binds while old connections linger in TIME_WAIT); never
  // SO_REUSEPORT, with which a second server on the port would silently take half the requests.
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, found->ai_addr, found->ai_addrlen) != 0 || ::listen(fd, SOMAXCONN) != 0) {
    const int e = errno;
    ::close(fd);
    if (e == EADDRINUSE)
      throw Error("cannot listen on " + where +
                  ": the port is in use (another `unscene view`?); choose another --port");
    throw Error("cannot listen on " + where + ": " + std::strerror(e));
  }
  sockaddr_storage bound{};
  socklen_t length = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &length);
  const int actual =
      ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                                        : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  if (impl_->listen_fd >= 0) ::close(impl_->listen_fd);
  impl_->listen_fd = fd;
  impl_->host_names = {host};
  return actual;
}

void WebServer::serve() {
  if (impl_->listen_fd < 0) throw Error("serve() before bind()");
  Impl& m = *impl_;
  auto finish = [&] {
    for (Lane* lane : {&m.quick_lane, &m.frame_lane}) {
      {
        std::lock_guard<std::mutex> lock(lane->mutex);
        lane->closed = true;
        lane->jobs.clear();
      }
      lane->ready.notify_all();
      for (std::thread& w : lane->threads) w.join();
      lane->threads.clear();
    }
    for (auto& [id, c] : impl_->connections) ::close(c.fd);
    impl_->connections.clear();
  };
  try {
    for (int i = 0; i < m.limits.workers; ++i)
      m.quick_lane.threads.emplace_back([&m] { m.work(m.quick_lane); });
    for (int i = 0; i < m.limits.frame_workers; ++i)
      m.frame_lane.threads.emplace_back([&m] {
        // A little below the other threads: when the cores are busy, JSON, files and the
        // sockets go first, and the frames (a user waiting on a picture anyway) absorb it.
        const id_t self = static_cast<id_t>(::gettid());
        ::setpriority(PRIO_PROCESS, self, std::min(19, ::getpriority(PRIO_PROCESS, self) + 5));
        m.work(m.frame_lane);
      });
    impl_->loop();
  } catch (...) {
    finish();
    throw;
  }
  finish();
}

void WebServer::stop() {
  impl_->stopping.store(true);
  impl_->wake();
}

}  // namespace unscene
