#include "viewer/web/live_session.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "render/map_image.h"
#include "render/renderer.h"
#include "sim/env.h"
#include "sim/episode_generator.h"
#include "sim/io.h"
#include "sim/random.h"
#include "viewer/run/record.h"
#include "viewer/run/recorder.h"
#include "viewer/run/run_driver.h"
#include "viewer/video/composer.h"
#include "viewer/video/rasterizer.h"

namespace unscene {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr const char* kPointSuffix = "+pointpred+pointnav";
constexpr const char* kGtPoint = "gtpoint+pointnav";
constexpr size_t kClosedKept = 256;  // closed sessions remembered for their error

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The mapper part of a point-predicting preset: mapgen for mapgen+pointpred+pointnav, none for
// pointpred+pointnav; empty for the other presets.
std::string mapper_of(const std::string& preset) {
  if (preset == std::string(kPointSuffix).substr(1)) return "none";
  if (ends_with(preset, kPointSuffix))
    return preset.substr(0, preset.size() - strlen(kPointSuffix));
  return {};
}

std::string preset_of_mapper(const std::string& mapper) {
  return mapper == "none" ? std::string(kPointSuffix).substr(1) : mapper + kPointSuffix;
}

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", s);
  return text;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// The action a request names; throws LiveError 400 for another word.
Action parse_live_action(const std::string& word) {
  static const std::vector<std::pair<std::string, Action>> words = {
      {"forward", Action::move_forward},
      {"left", Action::turn_left},
      {"right", Action::turn_right},
      {"stop", Action::stop}};
  for (const auto& [name, action] : words)
    if (name == word) return action;
  if (const auto action = parse_action(word)) return *action;
  throw LiveError(
      400, "unknown action '" + word.substr(0, 32) + "' (agent, forward, left, right or stop)");
}

// The agent's seed for an episode: the same episode gives the same agent in every session.
uint64_t live_seed(const std::string& episode_id) {
  uint64_t h = mix64(0x11fe);
  for (char c : episode_id) h = mix64(h ^ static_cast<unsigned char>(c));
  return h;
}

}  // namespace

std::vector<LiveComponent> live_components(const AgentOptions& stack) {
  std::vector<LiveComponent> out;
  const std::string mapper = mapper_of(stack.preset);
  if (mapper.empty() && stack.preset != kGtPoint) return out;
  if (!mapper.empty()) {
    LiveComponent c{"mapper", mapper, {}};
    for (const std::string& preset : preset_names())
      if (const std::string m = mapper_of(preset); !m.empty()) c.options.push_back(m);
    out.push_back(c);
  }
  out.push_back({"point", mapper.empty() ? "gtpoint" : "pointpred", {"pointpred", "gtpoint"}});
  out.push_back({"nav", stack.nav, {"planner", "oracle"}});
  return out;
}

AgentOptions swap_component(const AgentOptions& stack, const std::string& component,
                            const std::string& value, const std::string& before) {
  const std::vector<LiveComponent> components = live_components(stack);
  std::vector<std::string> names;
  for (const LiveComponent& c : components) names.push_back(c.name);
  const auto it = std::find_if(components.begin(), components.end(),
                               [&](const LiveComponent& c) { return c.name == component; });
  if (it == components.end())
    throw LiveError(400, "unknown component '" + component.substr(0, 32) + "' of " + stack.preset +
                             (names.empty() ? " (it has none to swap)"
                                            : " (swappable: " + joined(names) + ")"));
  if (std::find(it->options.begin(), it->options.end(), value) == it->options.end())
    throw LiveError(400, "component " + component + " cannot be '" + value.substr(0, 32) +
                             "' (one of " + joined(it->options) + ")");
  if (it->value == value)
    throw LiveError(400, "component " + component + " is " + value + " already");
  AgentOptions next = stack;
  if (component == "mapper") next.preset = preset_of_mapper(value);
  if (component == "nav") next.nav = value;
  if (component == "point")
    next.preset = value == "gtpoint" ? kGtPoint
                  : !before.empty()  ? before
                                     : std::string(kPointSuffix).substr(1);
  return next;
}

// An agent of one stack, with the ground truth it is handed (oracles only read it) over a pose
// of its own: it can be warmed up on a replay of the episode before it takes over.
struct LiveStack {
  AgentOptions options;
  std::unique_ptr<Pose> pose = std::make_unique<Pose>();
  std::unique_ptr<GroundTruth> truth;
  std::unique_ptr<Agent> agent;
};

struct LiveSessions::Session {
  std::mutex mutex;  // one request at a time
  std::string id;
  fs::path dir;
  std::optional<size_t> run;
  // Read by the reaper without the session's lock.
  std::atomic<bool> busy{false};
  std::atomic<Clock::rep> last_used{Clock::now().time_since_epoch().count()};
  bool closed = false;  // under `mutex`

  double idle_s() const {
    return std::chrono::duration<double>(Clock::now().time_since_epoch() -
                                         Clock::duration(last_used.load()))
        .count();
  }

  const House* house = nullptr;
  Episode episode;
  std::unique_ptr<RendererSensors> sensors;
  std::unique_ptr<Env> env;
  LiveStack stack;
  std::string preset_before_gtpoint;  // to swap the point back to the mapper it replaced
  int swaps = 0;
  Observation observation;
  std::vector<Action> actions;    // taken so far, for warming up a swapped-in agent
  std::vector<char> by_keyboard;  // per action: the keyboard's (1) or the agent's (0)
  std::optional<std::string> last_by;
  json forked_from = nullptr;  // {session, run, t}: the session this one forked from
  json forks = json::array();  // [{session, run, t}]: the sessions forked from this one
  json events = json::array();
  std::unique_ptr<RunRecorder> recorder;
  int recorded = 0;
  std::optional<EpisodeMetrics> metrics;  // once the episode has ended

  // The agent has seen the newest observation already: what it proposes to do, and what it
  // believed when it chose (recorded with the step that takes the action).
  std::optional<Action> proposal;
  AgentDebug pending;

  // The frames. Until the episode ends, from the open record as the recorder has it plus the
  // pending belief maps (the composer draws step k's beliefs from the agent's next decision,
  // made at step k's pose); then from the saved record.
  EpisodeRecord live_record;
  std::optional<EpisodeRecord> saved_record;
  std::unique_ptr<Composer> composer;
  bool composer_stale = true;
  std::unique_ptr<Rasterizer> rasterizer;
};

namespace {

// The agent decides on the newest observation (unless the episode has ended).
void propose(LiveSessions::Session& s) {
  s.proposal.reset();
  s.pending = {};
  if (s.env->done()) return;
  s.proposal = s.stack.agent->act(s.observation);
  s.pending = s.stack.agent->debug();
}

// Brings the frames' record up to the recorder's, with the pending beliefs after its steps.
void sync_live_record(LiveSessions::Session& s) {
  EpisodeRecord& live = s.live_record;
  if (const EpisodeRecorder* open = s.recorder->open_episode()) {
    const EpisodeRecord& r = open->so_far();
    for (size_t k = live.steps.size(); k < r.steps.size(); ++k) live.steps.push_back(r.steps[k]);
    live.beliefs.resize(std::min(live.beliefs.size(), r.steps.size()));
    for (size_t k = live.beliefs.size(); k < r.beliefs.size(); ++k)
      live.beliefs.push_back(r.beliefs[k]);
  }
  if (live.steps.empty()) {
    // Before the first step: the start, as the recorder will record it.
    EpisodeRecorder start(*s.house, *s.env);
    start.record(s.pending);
    EpisodeRecord first = start.finish();
    live.episode = first.episode;
    live.steps = first.steps;
    live.beliefs = {s.pending.beliefs};
  }
  live.beliefs.resize(live.steps.size());
  live.beliefs.push_back(s.pending.beliefs);
  // A record without any maps has none at all, as a saved one (the composer says so).
  if (std::none_of(live.beliefs.begin(), live.beliefs.end(),
                   [](const std::optional<BeliefMaps>& b) { return b.has_value(); }))
    live.beliefs.clear();
}

}  // namespace

LiveSessions::LiveSessions(LiveOptions options)
    : options_(std::move(options)), houses_(options_.houses) {
  if (options_.agents.empty()) options_.agents = {"mapgen+pointpred+pointnav"};
  if (options_.max_sessions < 1) throw UsageError("--live needs room for at least one session");
  if (!(options_.idle_timeout_s > 0)) throw UsageError("the live idle timeout must be positive");
  for (const std::string& preset : options_.agents) {
    AgentOptions a(preset, options_.nav);
    a.models_dir = options_.models_dir;
    check_agent_options(a);
  }
  episodes_ = load_episodes(options_.episodes);
  if (episodes_.empty()) throw Error(options_.episodes.string() + ": no episodes");
  check_episodes_against_houses(episodes_, houses_, options_.episodes.string());
  make_directories(options_.out);
  if (options_.reaper)
    reaper_ = std::thread([this] {
      const auto period = std::chrono::duration<double>(std::min(1.0, options_.idle_timeout_s / 4));
      std::unique_lock<std::mutex> lock(mutex_);
      while (!stopping_) {
        wake_.wait_for(lock, period);
        if (stopping_) break;
        lock.unlock();
        reap();
        lock.lock();
      }
    });
}

LiveSessions::~LiveSessions() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (reaper_.joinable()) reaper_.join();
  // Every run directory is completed, as a close would.
  std::vector<std::shared_ptr<Session>> open;
  for (auto& [id, s] : sessions_) open.push_back(s);
  for (const auto& s : open) {
    std::lock_guard<std::mutex> lock(s->mutex);
    try {
      close_session(*s, "the server stopped");
    } catch (const std::exception&) {
      // A destructor reports nothing; the run's run.json says "running".
    }
  }
}

std::string LiveSessions::catalogue() const {
  json episodes = json::array();
  for (const Episode& e : episodes_)
    episodes.push_back({{"episode_id", e.episode_id},
                        {"scene_id", e.scene_id},
                        {"target_room_type", std::string(name_of(e.target))},
                        {"geodesic_distance", e.geodesic_distance}});
  json agents = json::array();
  for (const std::string& preset : options_.agents) {
    json components = json::array();
    for (const LiveComponent& c : live_components(AgentOptions(preset, options_.nav)))
      components.push_back({{"name", c.name}, {"value", c.value}, {"options", c.options}});
    agents.push_back(
        {{"preset", preset}, {"label", paper_label(preset)}, {"components", components}});
  }
  return dump({{"episodes", episodes},
               {"houses", houses_.ids()},
               {"agents", agents},
               {"nav", options_.nav},
               {"out", options_.out.string()},
               {"max_sessions", options_.max_sessions},
               {"idle_timeout_s", options_.idle_timeout_s}});
}

std::string LiveSessions::list() {
  json out = json::array();
  std::vector<std::shared_ptr<Session>> open;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, s] : sessions_) open.push_back(s);
  }
  for (const auto& s : open) {
    std::lock_guard<std::mutex> lock(s->mutex);
    if (s->closed) continue;
    out.push_back({{"session", s->id},
                   {"run", s->run ? json(*s->run) : json(nullptr)},
                   {"episode_id", s->episode.episode_id},
                   {"t", static_cast<int>(s->actions.size())},
                   {"idle_s", s->idle_s()}});
  }
  return dump(out);
}

int LiveSessions::open_sessions() {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(sessions_.size());
}

std::shared_ptr<LiveSessions::Session> LiveSessions::find(const std::string& session) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = sessions_.find(session);
  if (it != sessions_.end()) return it->second;
  const auto gone = closed_.find(session);
  if (gone != closed_.end()) throw LiveError(410, "live session " + session + " " + gone->second);
  throw LiveError(404, "no live session '" + session.substr(0, 64) + "'");
}

namespace {

// Makes the stack's agent for the session's episode and brings it to the session's step: a
// replay Env (on the session's sensors) walks the actions taken so far, the agent seeing
// each observation as the old one did. Throws Error when the stack cannot be made.
LiveStack make_stack(const AgentOptions& options, const House& house, const Episode& episode,
                     Sensors* sensors, const std::vector<Action>& actions, const Pose& now) {
  LiveStack stack;
  stack.options = options;
  Env replay(house, sensors);
  Observation o = replay.reset(episode);
  *stack.pose = replay.pose();
  // The agent keeps a reference to its truth; its pose follows the replay, then the session.
  stack.truth = std::make_unique<GroundTruth>(house, episode, *stack.pose);
  stack.agent = make_agent(options, *stack.truth, live_seed(episode.episode_id));
  stack.agent->reset(o);
  for (Action a : actions) {
    stack.agent->act(o);
    o = replay.step(a);
    *stack.pose = replay.pose();
  }
  if ((stack.pose->position - now.position).norm() > 1e-6 ||
      std::abs(stack.pose->yaw - now.yaw) > 1e-9)
    throw Error("the replay of episode " + episode.episode_id + " left the agent elsewhere");
  return stack;
}

}  // namespace

std::string LiveSessions::create(const std::string& episode_id, const std::string& preset,
                                 const std::string& nav) {
  const auto e = std::find_if(episodes_.begin(), episodes_.end(),
                              [&](const Episode& x) { return x.episode_id == episode_id; });
  if (e == episodes_.end())
    throw LiveError(404, "no episode '" + episode_id.substr(0, 64) + "' in " +
                             options_.episodes.filename().string());
  return open_session(*e, preset, nav);
}

const House& LiveSessions::house_of(const std::string& house_id) {
  if (!houses_.has(house_id))
    throw LiveError(404,
                    "no house '" + house_id.substr(0, 64) + "' in " + options_.houses.string());
  return houses_.get(house_id);
}

std::string LiveSessions::house(const std::string& house_id) {
  const House& h = house_of(house_id);
  json targets = json::array();
  for (int t = 0; t < kNumTargetTypes; ++t)
    for (const Room& room : h.plan().rooms)
      if (index_of(room.type) == t) {
        targets.push_back(std::string(name_of(room.type)));
        break;
      }
  const MapGrid& g = h.topdown.grid;
  return dump({{"scene_id", house_id},
               {"targets", targets},
               {"grid",
                {{"origin_x", g.origin_x},
                 {"origin_z", g.origin_z},
                 {"metres_per_cell", g.metres_per_cell},
                 {"rows", g.rows},
                 {"cols", g.cols}}}});
}

std::string LiveSessions::house_map_png(const std::string& house_id) {
  // The frame's allocentric map without the fog of war.
  return encode_png(house_map_image(house_of(house_id).topdown));
}

std::string LiveSessions::create_at(const std::string& house_id, double x, double z, double yaw_deg,
                                    const std::string& target, const std::string& preset,
                                    const std::string& nav) {
  const House& h = house_of(house_id);
  const std::optional<RoomType> type = parse_room_type(target);
  if (!type)
    throw LiveError(400, "unknown target type '" + target.substr(0, 32) +
                             "' (bathroom, bedroom, dining_room, kitchen or living_room)");
  if (!std::isfinite(x) || !std::isfinite(z) || !std::isfinite(yaw_deg))
    throw LiveError(400, "the start and heading must be numbers");
  Episode e;
  try {
    e = make_episode(h, Vec3(x, h.grid.height(), z), yaw_deg * M_PI / 180, *type, "click");
  } catch (const Error& error) {
    throw LiveError(400, "no episode from this click: " + std::string(error.what()));
  }
  {
    // Numbered once made, so that refused clicks leave no gaps.
    std::lock_guard<std::mutex> lock(mutex_);
    e.episode_id = "click-" + std::to_string(next_click_++);
  }
  e.scene_id = house_id;  // the id the house set knows it by
  return open_session(e, preset, nav);
}

std::string LiveSessions::open_session(const Episode& episode, const std::string& preset,
                                       const std::string& nav) {
  AgentOptions stack(preset.empty() ? options_.agents.front() : preset,
                     nav.empty() ? options_.nav : nav);
  stack.models_dir = options_.models_dir;
  if (std::find(options_.agents.begin(), options_.agents.end(), stack.preset) ==
      options_.agents.end())
    throw LiveError(400, "agent '" + stack.preset.substr(0, 64) +
                             "' is not offered (--agent): " + joined(options_.agents));
  if (stack.nav != "planner" && stack.nav != "oracle")
    throw LiveError(400, "nav must be planner or oracle, not '" + stack.nav.substr(0, 32) + "'");

  const auto s = register_session();
  {
    std::lock_guard<std::mutex> lock(s->mutex);
    try {
      start_session(*s, episode, stack);
      s->events.push_back({{"t", 0}, {"text", stack.preset + ", nav " + stack.nav}});
    } catch (...) {
      unregister(*s);
      throw;
    }
  }
  s->last_used = Clock::now().time_since_epoch().count();
  s->busy = false;
  std::lock_guard<std::mutex> lock(s->mutex);
  return state_of(*s);
}

std::shared_ptr<LiveSessions::Session> LiveSessions::register_session() {
  auto s = std::make_shared<Session>();
  std::lock_guard<std::mutex> lock(mutex_);
  int open = 0;
  for (auto& [id, other] : sessions_) open += !other->closed;
  if (open >= options_.max_sessions)
    throw LiveError(503, "at most " + std::to_string(options_.max_sessions) +
                             " live sessions are open; close one (or wait " +
                             seconds_text(options_.idle_timeout_s) +
                             " s for an idle one to be closed)");
  std::error_code ec;
  while (fs::exists(options_.out / ("live-" + std::to_string(next_number_)), ec)) ++next_number_;
  s->id = "live-" + std::to_string(next_number_++);
  s->dir = options_.out / s->id;
  s->busy = true;  // not reaped while it is being made
  sessions_[s->id] = s;
  return s;
}

void LiveSessions::unregister(Session& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  sessions_.erase(s.id);
}

void LiveSessions::start_session(Session& s, const Episode& e, const AgentOptions& stack) {
  s.house = &houses_.get(e.scene_id);
  s.episode = e;
  CameraSettings camera;
  camera.width = camera.height = options_.resolution;
  // Always rendered: a swap may bring in a component that sees (the depth planner).
  s.sensors = std::make_unique<RendererSensors>(make_renderer("gl", s.house->scene, camera));
  s.env = std::make_unique<Env>(*s.house, s.sensors.get());
  s.observation = s.env->reset(s.episode);
  s.stack = make_stack(stack, *s.house, s.episode, s.sensors.get(), {}, s.env->pose());
  propose(s);
  RecorderOptions r;
  r.out = s.dir;
  r.houses = options_.houses;
  r.agent = stack.preset;
  r.nav = stack.nav;
  r.episodes = options_.episodes.string();
  r.renderer = "gl";
  r.resolution = options_.resolution;
  r.command = "unscene view --live (session " + s.id + ")";
  s.recorder = std::make_unique<RunRecorder>(r);
  s.recorder->start_episode(*s.house, *s.env, "gl");
  sync_live_record(s);
  if (on_new_run) s.run = on_new_run(s.dir);
}

void LiveSessions::take(Session& s, Action action, bool by_agent, bool replayed) {
  const int t = static_cast<int>(s.actions.size());
  s.observation = s.env->step(action);
  *s.stack.pose = s.env->pose();
  s.actions.push_back(action);
  s.by_keyboard.push_back(by_agent ? 0 : 1);
  s.last_by = by_agent ? "agent" : "keyboard";
  std::vector<std::pair<std::string, double>> scalars = {{"keyboard", by_agent ? 0.0 : 1.0},
                                                         {"stack", double(s.swaps)}};
  if (replayed) scalars.emplace_back("replayed", 1.0);
  s.recorder->log_step(action, s.pending, scalars);
  propose(s);
  if (s.env->done()) {
    s.composer.reset();
    s.metrics = s.recorder->end_episode();
    ++s.recorded;
    s.saved_record = load_run_record(s.dir, s.episode.episode_id);
    s.live_record = {};
    s.composer_stale = true;
    s.events.push_back(
        {{"t", t + 1}, {"text", "episode ended: " + std::string(name_of(s.metrics->outcome))}});
  } else if (!replayed) {
    sync_live_record(s);
  }
}

namespace {

// Marks the session in use for one request; its idle time starts again when it ends.
template <typename S>
struct Use {
  explicit Use(S& s) : session(s) {
    session.busy = true;
    lock = std::unique_lock<std::mutex>(session.mutex);
  }
  ~Use() {
    session.last_used = Clock::now().time_since_epoch().count();
    session.busy = false;
  }
  S& session;
  std::unique_lock<std::mutex> lock;
};

void check_open(bool closed, const std::string& id) {
  // Closed between the lookup and the lock.
  if (closed) throw LiveError(410, "live session " + id + " is closed");
}

void check_expected(std::optional<int> expect, int t, const std::string& id) {
  if (expect && *expect != t)
    throw LiveError(409, "live session " + id + " is at step " + std::to_string(t) + ", not " +
                             std::to_string(*expect) +
                             " (another client acted on it); reload its state");
}

}  // namespace

std::string LiveSessions::state(const std::string& session) {
  const auto s = find(session);
  Use use(*s);
  check_open(s->closed, session);
  return state_of(*s);
}

std::string LiveSessions::step(const std::string& session, const std::string& action,
                               std::optional<int> expect) {
  const auto s = find(session);
  const bool by_agent = action == "agent";
  const Action chosen = by_agent ? Action::stop : parse_live_action(action);
  Use use(*s);
  check_open(s->closed, session);
  const int t = static_cast<int>(s->actions.size());
  check_expected(expect, t, session);
  if (s->env->done())
    throw LiveError(409, "episode " + s->episode.episode_id + " of live session " + session +
                             " has ended at step " + std::to_string(t) + "; start another episode");
  // The agent has seen every observation and proposed; the keyboard may overrule it.
  assert(s->proposal);
  take(*s, by_agent ? *s->proposal : chosen, by_agent);
  return state_of(*s);
}

std::string LiveSessions::fork(const std::string& session, const std::string& component,
                               const std::string& value, std::optional<int> expect) {
  const auto parent = find(session);
  AgentOptions next;
  Episode episode;
  std::vector<Action> actions;
  std::vector<char> by_keyboard;
  std::string change;
  std::optional<size_t> parent_run;
  std::string parent_preset;
  {
    Use use(*parent);
    check_open(parent->closed, session);
    check_expected(expect, static_cast<int>(parent->actions.size()), session);
    if (parent->env->done())
      throw LiveError(409, "episode " + parent->episode.episode_id + " has ended; nothing to fork");
    next = swap_component(parent->stack.options, component, value, parent->preset_before_gtpoint);
    try {
      check_agent_options(next);
    } catch (const Error& e) {
      throw LiveError(400, "cannot fork with " + component + " " + value + ": " + e.what());
    }
    for (const LiveComponent& c : live_components(parent->stack.options))
      if (c.name == component) change = component + ": " + c.value + " -> " + value;
    episode = parent->episode;
    actions = parent->actions;
    by_keyboard = parent->by_keyboard;
    parent_run = parent->run;
    parent_preset = parent->stack.options.preset;
  }
  const int t = static_cast<int>(actions.size());
  const auto f = register_session();
  {
    std::lock_guard<std::mutex> lock(f->mutex);
    try {
      // The new stack from the start, walked through the parent's actions: its record holds
      // the same path to step t, with its own beliefs, each step marked `replayed`.
      start_session(*f, episode, next);
      if (component == "point" && value == "gtpoint") f->preset_before_gtpoint = parent_preset;
      for (size_t k = 0; k < actions.size(); ++k) take(*f, actions[k], !by_keyboard[k], true);
      sync_live_record(*f);
      f->forked_from = {
          {"session", session}, {"run", parent_run ? json(*parent_run) : json(nullptr)}, {"t", t}};
      f->events.push_back(
          {{"t", 0}, {"text", next.preset + ", nav " + next.nav + " (replaying " + session + ")"}});
      f->events.push_back({{"t", t}, {"text", "forked from " + session + ": " + change}});
    } catch (...) {
      unregister(*f);
      throw;
    }
  }
  f->last_used = Clock::now().time_since_epoch().count();
  f->busy = false;
  {
    Use use(*parent);
    if (!parent->closed && parent->episode.episode_id == episode.episode_id) {
      parent->forks.push_back(
          {{"session", f->id}, {"run", f->run ? json(*f->run) : json(nullptr)}, {"t", t}});
      parent->events.push_back({{"t", t}, {"text", "forked into " + f->id + ": " + change}});
    }
  }
  std::lock_guard<std::mutex> lock(f->mutex);
  return state_of(*f);
}

std::string LiveSessions::swap(const std::string& session, const std::string& component,
                               const std::string& value, std::optional<int> expect) {
  const auto s = find(session);
  Use use(*s);
  check_open(s->closed, session);
  const int t = static_cast<int>(s->actions.size());
  check_expected(expect, t, session);
  if (s->env->done())
    throw LiveError(409, "episode " + s->episode.episode_id + " has ended; nothing to swap");
  AgentOptions next = swap_component(s->stack.options, component, value, s->preset_before_gtpoint);
  const std::string old_value = [&] {
    for (const LiveComponent& c : live_components(s->stack.options))
      if (c.name == component) return c.value;
    return std::string();
  }();
  try {
    check_agent_options(next);
  } catch (const Error& e) {
    throw LiveError(400,
                    std::string("cannot swap ") + component + " to " + value + ": " + e.what());
  }
  LiveStack made =
      make_stack(next, *s->house, s->episode, s->sensors.get(), s->actions, s->env->pose());
  if (component == "point" && value == "gtpoint")
    s->preset_before_gtpoint = s->stack.options.preset;
  s->stack = std::move(made);
  ++s->swaps;
  propose(*s);  // the new agent's beliefs at this step
  sync_live_record(*s);
  s->composer_stale = true;  // the frame's labels follow the new stack's point (predicted or aim)
  s->events.push_back({{"t", t},
                       {"text", component + ": " + old_value + " -> " + value + " (" + next.preset +
                                    ", nav " + next.nav + ")"}});
  return state_of(*s);
}

std::string LiveSessions::next_episode(const std::string& session, const std::string& episode_id) {
  const auto s = find(session);
  Use use(*s);
  check_open(s->closed, session);
  if (!s->env->done())
    throw LiveError(409, "episode " + s->episode.episode_id + " of live session " + session +
                             " is still open at step " + std::to_string(s->actions.size()) +
                             "; STOP it first");
  const auto e = std::find_if(episodes_.begin(), episodes_.end(),
                              [&](const Episode& x) { return x.episode_id == episode_id; });
  if (e == episodes_.end())
    throw LiveError(404, "no episode '" + episode_id.substr(0, 64) + "' in " +
                             options_.episodes.filename().string());
  // A run holds an episode once: one recorded already in this session is refused.
  std::error_code ec;
  if (fs::exists(s->dir / "episodes" / e->episode_id / "metrics.json", ec))
    throw LiveError(409, "live session " + session + " has recorded episode " + e->episode_id +
                             " already; start a new session for it");
  const House& house = houses_.get(e->scene_id);
  if (&house != s->house) {
    CameraSettings camera;
    camera.width = camera.height = options_.resolution;
    s->sensors = std::make_unique<RendererSensors>(make_renderer("gl", house.scene, camera));
  }
  s->composer.reset();
  s->saved_record.reset();
  s->live_record = {};
  s->house = &house;
  s->episode = *e;
  s->env = std::make_unique<Env>(house, s->sensors.get());
  s->observation = s->env->reset(*e);
  s->actions.clear();
  s->by_keyboard.clear();
  s->forked_from = nullptr;
  s->forks = json::array();
  s->metrics.reset();
  s->last_by.reset();
  s->swaps = 0;
  s->stack = make_stack(s->stack.options, house, s->episode, s->sensors.get(), {}, s->env->pose());
  propose(*s);
  s->recorder->start_episode(house, *s->env, "gl");
  sync_live_record(*s);
  s->composer_stale = true;
  s->events.push_back({{"t", 0},
                       {"text", "episode " + e->episode_id + ": " + s->stack.options.preset +
                                    ", nav " + s->stack.options.nav}});
  return state_of(*s);
}

void LiveSessions::close_session(Session& s, const std::string& why) {
  if (s.closed) return;
  s.closed = true;
  s.composer.reset();
  if (s.recorder) s.recorder->close();
  std::lock_guard<std::mutex> lock(mutex_);
  sessions_.erase(s.id);
  closed_[s.id] = why + "; its record is " + s.dir.string();
  if (closed_.size() > kClosedKept) closed_.erase(closed_.begin());
}

std::string LiveSessions::close(const std::string& session) {
  const auto s = find(session);
  Use use(*s);
  check_open(s->closed, session);
  json j = json::parse(state_of(*s));
  close_session(*s, "was closed");
  j["closed"] = true;
  return dump(j);
}

int LiveSessions::reap() {
  std::vector<std::shared_ptr<Session>> idle;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto limit = std::chrono::duration<double>(options_.idle_timeout_s);
    for (auto& [id, s] : sessions_)
      if (!s->busy && s->idle_s() > limit.count()) idle.push_back(s);
  }
  int closed = 0;
  for (const auto& s : idle) {
    std::unique_lock<std::mutex> lock(s->mutex, std::try_to_lock);
    if (!lock.owns_lock() || s->busy || s->closed) continue;  // in use again
    try {
      close_session(
          *s, "was closed after " + seconds_text(options_.idle_timeout_s) + " s without a request");
    } catch (const std::exception&) {
      // The run directory could not be completed; the session is gone all the same.
    }
    ++closed;
  }
  return closed;
}

std::string LiveSessions::frame_png(const std::string& session, std::optional<int> frame) {
  const auto s = find(session);
  Use use(*s);
  check_open(s->closed, session);
  if (s->composer_stale || !s->composer) {
    s->composer.reset();
    const EpisodeRecord& record = s->saved_record ? *s->saved_record : s->live_record;
    s->composer = std::make_unique<Composer>(*s->house, record);
    if (!s->rasterizer) s->rasterizer = std::make_unique<Rasterizer>();
    s->composer_stale = false;
  }
  // Before the episode ends, the latest frame is its newest step; after, its final frame.
  const int count = s->composer->frame_count();
  const int latest = s->env->done() ? count - 1 : count - 2;
  const int n = frame.value_or(latest);
  if (n < 0 || n > latest)
    throw LiveError(404, "no frame " + std::to_string(n) + " in live session " + session +
                             " (0 to " + std::to_string(latest) + ")");
  return encode_png(s->rasterizer->draw(s->composer->describe(n)));
}

std::string LiveSessions::state_of(Session& s) {
  const int t = static_cast<int>(s.actions.size());
  const Pose& pose = s.env->pose();
  json components = json::array();
  for (const LiveComponent& c : live_components(s.stack.options))
    components.push_back({{"name", c.name}, {"value", c.value}, {"options", c.options}});
  json last = nullptr;
  if (!s.actions.empty())
    last = {{"action", std::string(name_of(s.actions.back()))},
            {"by", s.last_by.value_or("agent")},
            {"collided", s.env->trajectory().back().collided}};
  json proposed = nullptr;
  if (s.proposal) proposed = std::string(name_of(*s.proposal));
  json metrics = nullptr;
  if (s.metrics)
    metrics = json::parse(metrics_to_json_line(s.episode.episode_id, s.episode.scene_id,
                                               s.episode.target, *s.metrics));
  const double distance = s.env->ground_truth().distance_to_target(pose.position);
  return dump({{"session", s.id},
               {"run", s.run ? json(*s.run) : json(nullptr)},
               {"dir", s.dir.string()},
               {"episode_id", s.episode.episode_id},
               {"scene_id", s.episode.scene_id},
               {"target_room_type", std::string(name_of(s.episode.target))},
               {"geodesic_distance", s.episode.geodesic_distance},
               {"t", t},
               {"frames", s.env->done() ? t + 2 : t + 1},
               {"done", s.env->done()},
               {"position", {pose.position.x(), pose.position.y(), pose.position.z()}},
               {"yaw_deg", pose.yaw * 180 / M_PI},
               {"distance_to_target", std::isfinite(distance) ? json(distance) : json(nullptr)},
               {"stack", {{"preset", s.stack.options.preset}, {"nav", s.stack.options.nav}}},
               {"components", components},
               {"last", last},
               {"proposed", proposed},
               {"events", s.events},
               {"forked_from", s.forked_from},
               {"forks", s.forks},
               {"metrics", metrics},
               {"episodes_recorded", s.recorded},
               {"idle_timeout_s", options_.idle_timeout_s}});
}

}  // namespace unscene
